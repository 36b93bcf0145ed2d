"""The compiled kernels' cache: whether it is filled, a message before the first compilation, and
compiling ahead of use (``flexland compile``).

flexland's Numba kernels are compiled with ``cache=True``: the first process that calls a kernel
compiles it (about a minute for everything a landing and the environment use) and writes the
machine code next to the sources (``__pycache__``, or ``NUMBA_CACHE_DIR`` when set); later
processes load it in a fraction of a second. :func:`announce` says so before the first
compilation; :func:`compile_kernels` runs one short case of each path so that the cache holds them
all (CI runs it before the tests, so that test timings exclude compilation).
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import sys

import numpy as np
from tqdm import tqdm

#: the subpackages and modules that hold compiled kernels.
KERNEL_PACKAGES = ("flexland_env.asteroid", "flexland_env.probe", "flexland_env.dynamics", "flexland_env.envs",
                   "flexland_env.contact")
MESSAGE = "compiling kernels, about a minute, once (the machine code is cached for later runs)"


#: the modules whose kernels a landing compiles first, and those of the environment (:func:`announce`).
LANDING_KERNELS = ("flexland_env.probe.shell_kernels", "flexland_env.dynamics.steppers.kernels")
ENV_KERNELS = ("flexland_env.dynamics.steppers.landers", "flexland_env.envs.step_kernels")


def _cached_dispatchers(modules):
    """Each compiled-with-cache kernel defined in ``modules`` (None: every module of :data:`KERNEL_PACKAGES`), once:
    ``(dispatcher, its cache)``."""
    from numba.core.dispatcher import Dispatcher

    seen = set()
    for module in _kernel_modules() if modules is None else map(importlib.import_module, modules):
        for value in vars(module).values():
            cache = getattr(value, "_cache", None) if isinstance(value, Dispatcher) else None
            if getattr(getattr(cache, "_cache_file", None), "_index_path", None) is None or id(value) in seen \
                    or value.py_func.__module__ != module.__name__:
                continue
            seen.add(id(value))
            yield value, cache


def clear_cache(modules: tuple[str, ...] | None = None) -> int:
    """Remove the cache index of every kernel of ``modules`` (None: every module of :data:`KERNEL_PACKAGES`), so that
    each is compiled afresh by the next process that calls it (its machine code, then unindexed, is overwritten);
    returns how many indexes it removed. Numba checks a cached kernel against its own source file only: after an edit
    of a kernel that kernels of other files call, their cached machine code is stale until cleared."""
    removed = 0
    for _, cache in _cached_dispatchers(modules):
        index = cache._cache_file._index_path
        if os.path.exists(index):
            os.remove(index)
            removed += 1
    return removed


def cached_kernels(modules: tuple[str, ...] | None = None) -> tuple[int, int]:
    """(kernels whose cache index exists, kernels compiled with ``cache=True``) in ``modules`` (None: every
    module of :data:`KERNEL_PACKAGES`).

    A kernel counts as cached when Numba's index file for it is where Numba looks for it; an index
    written for older sources is still counted (Numba then compiles again, without this module's notice).
    """
    found = list(_cached_dispatchers(modules))
    return sum(os.path.exists(cache._cache_file._index_path) for _, cache in found), len(found)


def _kernel_modules():
    for name in KERNEL_PACKAGES:
        package = importlib.import_module(name)
        yield package
        for info in pkgutil.walk_packages(getattr(package, "__path__", []), prefix=f"{name}."):
            if not info.name.endswith(".download"):
                yield importlib.import_module(info.name)


def announce(modules: tuple[str, ...] = LANDING_KERNELS, stream=None) -> bool:
    """Print :data:`MESSAGE` (to standard error) when none of the kernels of ``modules`` is cached yet, i.e.
    before the first compilation of what a tool uses; True when it did."""
    cached, total = cached_kernels(modules)
    if total and not cached:
        print(MESSAGE, file=stream or sys.stderr)
        return True
    return False


def _landing():
    from .dynamics import Simulator

    Simulator("paper_silicone").run(until=0.3)


def _contact(method: str):
    from .config import load_scene
    from .dynamics import Simulator
    from .dynamics.scenarios import flat_drop

    overrides = {"probe.edge_length": 0.15, "integrator.method": method, "integrator.fast_flight": False}
    Simulator(load_scene(None, {**overrides, **flat_drop(overrides, height=0.04, speed=0.05)})).run(until=0.5)


def _env(vector: bool):
    import gymnasium as gym

    import flexland_env  # noqa: F401  (registers FlexProbeLanding-v0)

    if vector:
        env = gym.make_vec("FlexProbeLanding-v0", num_envs=2, vectorization_mode="vector_entry_point")
        zero = np.zeros(env.action_space.shape, dtype=np.float32)
    else:
        env = gym.make("FlexProbeLanding-v0")
        zero = np.zeros(env.action_space.shape, dtype=np.float32)
    env.reset(seed=0)
    for _ in range(4):
        env.step(zero)
    env.close()


#: what :func:`compile_kernels` runs: (label, function, argument).
WARM_UPS = (
    ("landing scene: flight, damped kick, samples", _landing, None),
    ("flat drop on kick-drift: contact", _contact, "symplectic_euler"),
    ("flat drop on the implicit scheme", _contact, "implicit"),
    ("environment: the rigid rung", _env, False),
    ("native vector environment", _env, True),
)


def compile_kernels(progress: bool = True, clean: bool = False) -> dict:
    """Run each of :data:`WARM_UPS` once, so that the kernel cache holds what the tools and tests use (``clean``:
    :func:`clear_cache` first); returns the cached kernel counts before and after and the seconds each warm-up
    took."""
    import time

    if clean:
        clear_cache()
    before = cached_kernels()
    seconds = {}
    with tqdm(WARM_UPS, unit="case", desc="compile", disable=not progress) as bar:
        for label, function, argument in bar:
            bar.set_postfix_str(label)
            start = time.perf_counter()
            function() if argument is None else function(argument)
            seconds[label] = round(time.perf_counter() - start, 2)
    after = cached_kernels()
    return {"kernels": after[1], "cached_before": before[0], "cached_after": after[0], "seconds": seconds}
