"""Frozen results: every stepping method's output on short scenes, kept to the last bit.

    python scripts/freeze_results.py --check          # compare against tests/data/frozen_results.npz
    python scripts/freeze_results.py --write          # record them anew (after a change of the physics)

A refactoring must leave these numbers unchanged; a change of the physics or of a default records them
anew with ``--write`` and says why in ``docs/CHANGELOG.md``. Each case runs one method of the dynamics
core (kick-drift through a contact, RK45, the implicit scheme, the damped kick and the fast path of the
default landing, the rigid rung, the batched landers of the env and of its native vector form, the
flexible env, a committed policy; three of them also under the per-point contact law) and returns named
arrays: final states, sampled trajectories, ledger terms, metrics, observations, rewards.
``tests/test_frozen_results.py`` runs ``--check``.

Bit for bit holds on one machine and one set of numerical libraries: another processor (its BLAS kernels, the
code Numba's LLVM makes for it) or another NumPy, SciPy, Numba or BLAS changes the last bits of a contact
dynamics' results, and chaotic contact grows them. The file therefore records the machine it was written on
(:func:`machine`, key ``_machine``); ``--check`` on another machine says so, and the test is skipped there
with the reason (record them anew with ``--write`` on that machine to guard it).
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FROZEN = ROOT / "tests" / "data" / "frozen_results.npz"
CONFIGS = ROOT / "configs"
#: ledger terms in a fixed order.
LEDGER_TERMS = ("kinetic", "membrane", "bending", "gravitational", "centrifugal", "contact_spring",
                "material_dissipation", "collision_dissipation", "jet_work", "flight_freeze", "scheme_dissipation",
                "balance")
METRIC_TERMS = ("first_contact_time", "rebound_kinetic_energy", "escape_energy", "rest_time", "drift")
#: the per-point contact law (the model's law before the area law became the default), kept to the last bit.
PER_POINT = {"contact.law": "per_point"}
#: the key of the machine description in the file (not a result).
MACHINE_KEY = "_machine"


def machine() -> dict:
    """What the results' last bits depend on besides the code: the processor, the Python and the numerical
    libraries' versions, the BLAS implementation and the kernel set it chose for this processor."""
    import numba
    import scipy
    from llvmlite import binding
    from threadpoolctl import threadpool_info

    cpu = platform.processor()
    try:
        with open("/proc/cpuinfo") as info:
            cpu = next((line.split(":", 1)[1].strip() for line in info if line.startswith("model name")), cpu)
    except OSError:
        pass
    blas = sorted(f"{p.get('internal_api')} {p.get('version')} {p.get('architecture')}" for p in threadpool_info()
                  if p.get("user_api") == "blas")
    return {"cpu": cpu, "llvm_cpu": binding.get_host_cpu_name(), "arch": platform.machine(), "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__, "blas": blas}


def recorded_machine(frozen: dict) -> dict | None:
    """The machine a result set was recorded on (None for a file without the record)."""
    return json.loads(str(frozen[MACHINE_KEY])) if MACHINE_KEY in frozen else None


def _number(value) -> float:
    return float("nan") if value is None else float(value)


def _simulator_arrays(sim) -> dict:
    """A simulator's final state, ledger, events, samples and metrics as named arrays."""
    s = sim.state
    ledger = sim.ledger()
    metrics = sim.metrics()
    samples = sim.samples()
    out = {"time": np.array([s.time]), "origin": s.origin, "position": s.position, "velocity": s.velocity,
           "block_centre": s.block_centre, "block_velocity": s.block_velocity, "block_attitude": s.block_attitude,
           "block_rate": s.block_rate, "spring": s.spring, "integrals": s.integrals, "directors": s.directors,
           "ledger": np.array([getattr(ledger, k) for k in LEDGER_TERMS]),
           "metrics": np.array([_number(getattr(metrics, k)) for k in METRIC_TERMS]),
           "events": np.array([np.hstack([np.ravel(part) for part in event]) for event in sim.events],
                              dtype=float).reshape(len(sim.events), 6)}
    for key, column in samples.items():
        out[f"samples.{key}"] = column
    return out


def _land(config: str | None, overrides: dict, until: float | None = None) -> dict:
    from flexland_env.config import load_scene
    from flexland_env.dynamics import Simulator

    sim = Simulator(load_scene(config, overrides))
    sim.run(until)
    return _simulator_arrays(sim)


def case_default_landing() -> dict:
    """The main job: the paper's silicone scene over its 360 s (damped kick, kick-drift, fast path)."""
    return _land(str(CONFIGS / "paper_silicone.yaml"), {})


def case_steel_rigid(overrides: dict | None = None) -> dict:
    """The steel probe on the rigid rung over 40 s (the rigid contact stepper)."""
    return _land(str(CONFIGS / "paper_steel.yaml"), {"probe.model": "rigid", **(overrides or {})}, 40.0)


def _drop(base: dict, until: float) -> dict:
    from flexland_env.dynamics.scenarios import flat_drop

    return _land(None, {**base, **flat_drop(base, 0.05, 0.3, 0.05)}, until)


def case_kick_drift_contact(overrides: dict | None = None) -> dict:
    """Kick-drift through a contact: the coarse silicone chassis dropped onto a plane."""
    return _drop({"probe.edge_length": 0.15, "integrator.fast_flight": False, **(overrides or {})}, 0.4)


def case_per_point_kick_drift_contact() -> dict:
    """:func:`case_kick_drift_contact` under the per-point contact law."""
    return case_kick_drift_contact(PER_POINT)


def case_per_point_steel_rigid() -> dict:
    """:func:`case_steel_rigid` under the per-point contact law."""
    return case_steel_rigid(PER_POINT)


def case_rk45_flight() -> dict:
    """RK45 on the coarse chassis, tumbling in free flight."""
    return _land(None, {"probe.edge_length": 0.15, "integrator.method": "rk45", "integrator.rtol": 1e-5,
                        "integrator.atol": 1e-8, "integrator.fast_flight": False,
                        "initial.angular_velocity": [0.2, -0.1, 0.3]}, 0.02)


def case_implicit_steel() -> dict:
    """The implicit scheme at 1 ms: the steel chassis (flexible) dropped onto a plane."""
    return _drop({"probe.edge_length": 0.15, "probe.material": "steel", "integrator.method": "implicit",
                  "integrator.dt": 1e-3, "integrator.unsafe": True, "integrator.fast_flight": False}, 0.6)


def _env_rollout(env, seed: int, steps: int, action_seed: int) -> dict:
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed)
    observations, rewards, flags, landing = [obs], [], [], []
    for _ in range(steps):
        action = rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        flags.append([terminated, truncated])
        terms = info.get("reward_terms", {})
        landing.append([float(terms[k]) for k in sorted(terms)])
        if terminated or truncated:
            obs, _ = env.reset(seed=seed + 1000 + len(rewards))
            observations.append(obs)
    return {"observations": np.asarray(observations, dtype=float), "rewards": np.asarray(rewards, dtype=float),
            "flags": np.asarray(flags, dtype=float), "reward_terms": np.asarray(landing, dtype=float)}


def case_env_rigid(overrides: dict | None = None) -> dict:
    """The env's default (rigid rung), random throttles, short episodes so that resets happen."""
    import gymnasium as gym

    import flexland_env  # noqa: F401

    env = gym.make("FlexProbeLanding-v0", overrides={"time_limit": 30.0, **(overrides or {})})
    return _env_rollout(env, 3, 150, 11)


def case_per_point_env_rigid() -> dict:
    """:func:`case_env_rigid` (the env's batched landers) under the per-point contact law."""
    return case_env_rigid({f"scene.{key}": value for key, value in PER_POINT.items()})


def case_env_flexible() -> dict:
    """The env on the flexible chassis (coarse mesh), a few steps."""
    import gymnasium as gym

    import flexland_env  # noqa: F401

    env = gym.make("FlexProbeLanding-v0", overrides={"scene.probe.model": "flexible",
                                                     "scene.probe.edge_length": 0.15})
    return _env_rollout(env, 5, 4, 12)


def case_vector_env() -> dict:
    """The native vector env of 4, random throttles, autoreset, two threads."""
    import gymnasium as gym

    import flexland_env  # noqa: F401

    envs = gym.make_vec("FlexProbeLanding-v0", num_envs=4, vectorization_mode="vector_entry_point",
                        overrides={"time_limit": 20.0})
    rng = np.random.default_rng(13)
    obs, _ = envs.reset(seed=21)
    observations, rewards, flags = [obs], [], []
    for _ in range(120):
        obs, reward, terminated, truncated, _ = envs.step(rng.uniform(-1.0, 1.0, envs.action_space.shape)
                                                          .astype(np.float32))
        observations.append(obs)
        rewards.append(reward)
        flags.append(np.stack([terminated, truncated]))
    envs.close()
    return {"observations": np.asarray(observations, dtype=float), "rewards": np.asarray(rewards, dtype=float),
            "flags": np.asarray(flags, dtype=float)}


def case_policy() -> dict:
    """The committed PPO policy and the passive probe over three held-out starts (agents.evaluate)."""
    sys.path.insert(0, str(ROOT))
    from agents.evaluate import Policy, evaluate
    from agents.passive import OUTCOMES

    summary = evaluate(Policy(ROOT / "policies" / "ppo50"), 3, 1000)
    out = {}
    for controller in ("policy", "passive"):
        records = summary["episodes"][controller]
        keys = ("seed", "steps", "return", "drift", "rest_time", "first_contact_time", "drift_from_site",
                "propellant_used")
        out[controller] = np.array([[_number(r[k]) for k in keys] for r in records])
        out[f"{controller}_outcomes"] = np.array([OUTCOMES.index(r["outcome"]) for r in records])
    return out


CASES = {name[len("case_"):]: fn for name, fn in sorted(globals().items()) if name.startswith("case_")}


def compute(names=None, progress: bool = True) -> dict:
    """Run the cases (all, or ``names``) and return their arrays, keyed ``case/name``."""
    from tqdm import tqdm

    out = {}
    names = list(CASES) if names is None else names
    for name in tqdm(names, desc="frozen cases", disable=not progress):
        for key, value in CASES[name]().items():
            out[f"{name}/{key}"] = np.asarray(value, dtype=float)
    return out


def compare(now: dict, frozen: dict) -> list[str]:
    """What differs between two result sets: one line per array (missing, reshaped, or not bit for bit)."""
    problems = []
    for key in sorted((set(now) | set(frozen)) - {MACHINE_KEY}):
        if key not in frozen or key not in now:
            problems.append(f"{key}: only in the {'new' if key in now else 'frozen'} results")
            continue
        a, b = now[key], frozen[key]
        if a.shape != b.shape:
            problems.append(f"{key}: shape {a.shape} against the frozen {b.shape}")
        elif not np.array_equal(a, b, equal_nan=True):
            scale = np.maximum(np.abs(b), 1e-300)
            diff = np.where(np.isnan(a) & np.isnan(b), 0.0, np.abs(a - b) / scale)
            problems.append(f"{key}: differs, largest relative difference {np.nanmax(diff):.3g}")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    action = parser.add_mutually_exclusive_group(required=True)
    action.add_argument("--check", action="store_true", help=f"compare against {FROZEN.relative_to(ROOT)}")
    action.add_argument("--write", action="store_true", help="record the results anew")
    parser.add_argument("--cases", nargs="+", choices=sorted(CASES), help="only these cases (default: all)")
    args = parser.parse_args(argv)
    now = compute(args.cases)
    if args.write:
        FROZEN.parent.mkdir(parents=True, exist_ok=True)
        kept = {}
        if args.cases and FROZEN.exists():
            with np.load(FROZEN) as old:
                kept = {k: old[k] for k in old.files if k.split("/")[0] not in args.cases and k != MACHINE_KEY}
                if recorded_machine(old) != machine():
                    parser.error("--cases: the other cases were recorded on another machine or with other "
                                 "libraries; record all cases (no --cases)")
        tmp = FROZEN.with_suffix(".tmp.npz")
        np.savez_compressed(tmp, **kept, **now, **{MACHINE_KEY: np.array(json.dumps(machine()))})
        tmp.replace(FROZEN)
        print(json.dumps({"written": str(FROZEN.relative_to(ROOT)), "arrays": len(kept) + len(now)}))
        return 0
    with np.load(FROZEN) as data:
        frozen = {k: data[k] for k in data.files
                  if args.cases is None or k.split("/")[0] in args.cases or k == MACHINE_KEY}
    problems = compare(now, frozen)
    same = recorded_machine(frozen) == machine()
    print(json.dumps({"arrays": len(now), "differing": problems, "recorded_on_this_machine": same}, indent=2))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
