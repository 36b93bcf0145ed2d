"""The distributions a campaign draws its parameters from, and the unit-cube designs behind the draws.

Every drawn value is the inverse CDF of a number u in (0, 1): ``Distribution.value(u)``. A campaign's
landing i has one u per drawn parameter, from one of two designs (:func:`unit_design`):

* ``random``: independent uniforms, each parameter's from its own stream
  (``numpy.random.default_rng([seed, i, stream])``, the stream a number made from the parameter's name),
  so landing i depends only on (seed, i);
* ``sobol``: Saltelli's extension of the scrambled Sobol' sequence (SALib's ``sample.sobol``, first
  order and total indices: blocks of D + 2 rows for D parameters), whose first rows do not depend on
  how many are drawn, so landing i again depends only on (seed, i); the Sobol' indices need it (its
  dimensions go to the parameters in the sorted order of their names).

A distribution is written in a campaign file as a one-key mapping:

* ``{uniform: [low, high]}``
* ``{normal: [mean, sd]}``, optionally ``within: [low, high]`` (truncated to that interval)
* ``{log_uniform: [low, high]}`` with 0 < low <= high
* ``{choice: [a, b, ...]}``, optionally ``weights: [w_a, w_b, ...]`` (default: equally likely)

and a plain value (a number or a string) is a constant.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import warnings

import numpy as np
from scipy.stats import norm

from ..config import ConfigError

KINDS = ("uniform", "normal", "log_uniform", "choice")
#: the design's numbers are kept this far inside (0, 1), so that an unbounded normal stays finite.
U_MARGIN = 1e-12
#: an untruncated normal is checked against its field's limits at mean +- this many sd.
NORMAL_REACH = 8.0


def _numbers(field: str, value, count: int | None = None) -> list[float]:
    ok = (isinstance(value, (list, tuple)) and (count is None or len(value) == count)
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value))
    if not ok:
        raise ConfigError(f"{field}={value!r}: must be a list of {count or 'some'} finite numbers")
    return [float(v) for v in value]


@dataclasses.dataclass(frozen=True)
class Distribution:
    """One parameter's distribution: ``kind`` (one of :data:`KINDS`, or ``constant``), its ``args`` (the
    list after the kind's key), ``within`` (a normal's truncation interval, or None) and ``weights`` (a
    choice's, normalised)."""

    kind: str
    args: tuple
    within: tuple | None = None
    weights: tuple | None = None

    @property
    def drawn(self) -> bool:
        return self.kind != "constant"

    @property
    def numeric(self) -> bool:
        """True when every value it gives is a number (a choice of strings is not)."""
        values = self.args if self.kind in ("choice", "constant") else (0.0,)
        return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)

    def value(self, u: float):
        """The value at cumulative probability ``u`` in (0, 1) (a constant ignores it)."""
        if self.kind == "constant":
            return self.args[0]
        if self.kind == "choice":
            return self.args[self.index(u)]
        u = min(max(float(u), U_MARGIN), 1.0 - U_MARGIN)
        if self.kind == "uniform":
            low, high = self.args
            return low + u * (high - low)
        if self.kind == "log_uniform":
            low, high = self.args
            return math.exp(math.log(low) + u * (math.log(high) - math.log(low)))
        mean, sd = self.args
        if self.within is None:
            return float(mean + sd * norm.ppf(u))
        a, b = norm.cdf((self.within[0] - mean) / sd), norm.cdf((self.within[1] - mean) / sd)
        return float(min(max(mean + sd * norm.ppf(a + u * (b - a)), self.within[0]), self.within[1]))

    def index(self, u: float) -> int:
        """A choice's index at cumulative probability ``u``."""
        edges = np.cumsum(self.weights)
        return int(min(np.searchsorted(edges, u, side="right"), len(self.args) - 1))

    def extremes(self) -> list:
        """The values that bound what it gives (a choice: every value), to check against a field's limits."""
        if self.kind in ("choice", "constant"):
            return list(self.args)
        if self.kind == "normal" and self.within is None:
            mean, sd = self.args
            return [mean - NORMAL_REACH * sd, mean + NORMAL_REACH * sd]
        return list(self.within if self.kind == "normal" else self.args)

    def describe(self) -> object:
        """The distribution as written in a campaign file."""
        if self.kind == "constant":
            return self.args[0]
        out: dict = {self.kind: list(self.args)}
        if self.within is not None:
            out["within"] = list(self.within)
        if self.weights is not None and len(set(self.weights)) > 1:
            out["weights"] = list(self.weights)
        return out


def parse_distribution(field: str, spec) -> Distribution:
    """A :class:`Distribution` from its campaign-file form (see the module docstring); errors name ``field``."""
    if not isinstance(spec, dict):
        if isinstance(spec, bool) or not isinstance(spec, (int, float, str)) or (
                isinstance(spec, float) and not math.isfinite(spec)):
            raise ConfigError(f"{field}={spec!r}: must be a finite number, a string or a distribution "
                              f"({', '.join(KINDS)})")
        return Distribution("constant", (spec,))
    kinds = [k for k in spec if k in KINDS]
    extra = sorted(set(spec) - set(KINDS) - {"within", "weights"})
    if len(kinds) != 1 or extra:
        raise ConfigError(f"{field}={spec!r}: must have exactly one of {list(KINDS)} "
                          f"(and for normal 'within', for choice 'weights')")
    kind = kinds[0]
    if "within" in spec and kind != "normal":
        raise ConfigError(f"{field}.within: only a normal distribution takes 'within'")
    if "weights" in spec and kind != "choice":
        raise ConfigError(f"{field}.weights: only a choice takes 'weights'")
    where = f"{field}.{kind}"
    if kind == "choice":
        values = spec[kind]
        if not isinstance(values, (list, tuple)) or not values or not all(
                isinstance(v, (int, float, str)) and not isinstance(v, bool) for v in values):
            raise ConfigError(f"{where}={values!r}: must be a non-empty list of numbers or strings")
        weights = [1.0] * len(values)
        if "weights" in spec:
            weights = _numbers(f"{field}.weights", spec["weights"], len(values))
            if any(w < 0 for w in weights) or sum(weights) <= 0:
                raise ConfigError(f"{field}.weights={spec['weights']!r}: must be >= 0 with a positive sum")
        total = sum(weights)
        return Distribution(kind, tuple(values), weights=tuple(w / total for w in weights))
    low, high = _numbers(where, spec[kind], 2)
    if kind == "normal":
        if high <= 0:
            raise ConfigError(f"{where}={spec[kind]!r}: must be [mean, sd] with sd > 0")
        within = None
        if "within" in spec:
            a, b = _numbers(f"{field}.within", spec["within"], 2)
            if not a < b:
                raise ConfigError(f"{field}.within={spec['within']!r}: must be [low, high] with low < high")
            within = (a, b)
        return Distribution(kind, (low, high), within=within)
    if not low <= high:
        raise ConfigError(f"{where}={spec[kind]!r}: must be [low, high] with low <= high")
    if kind == "log_uniform" and low <= 0:
        raise ConfigError(f"{where}={spec[kind]!r}: must be [low, high] with 0 < low <= high")
    return Distribution(kind, (low, high))


def _stream(name: str) -> int:
    """A parameter's own random stream: a number from its name (stable across processes and versions)."""
    return int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "little")


def unit_design(sampling: str, seed: int, names: list[str], start: int, stop: int) -> np.ndarray:
    """The design's rows ``start .. stop - 1`` for the drawn parameters ``names``: (stop - start, len(names))
    numbers in (0, 1), column k for ``names[k]`` (see the module docstring). Each number depends only on
    (``sampling``, ``seed``, its row, the set of names): with ``random`` a parameter draws from its own
    stream (``default_rng([seed, i, stream of its name])``), so adding a parameter or writing them in
    another order changes no other's draws; with ``sobol`` the dimensions go to the names in sorted order."""
    if not names:
        return np.zeros((stop - start, 0))
    if sampling == "random":
        streams = [_stream(name) for name in names]
        return np.array([[np.random.default_rng([seed, i, s]).random() for s in streams] for i in range(start, stop)])
    from SALib.sample import sobol

    order = sorted(names)
    block = len(names) + 2
    base = -(-stop // block)
    problem = {"num_vars": len(names), "names": order, "bounds": [[0.0, 1.0]] * len(names)}
    with warnings.catch_warnings():  # SALib warns when the base count is not a power of two
        warnings.simplefilter("ignore")
        rows = sobol.sample(problem, max(base, 1), calc_second_order=False, seed=seed)
    return rows[start:stop][:, [order.index(name) for name in names]]
