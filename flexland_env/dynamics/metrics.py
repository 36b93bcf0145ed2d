"""Landing metrics from a run's contact events and samples (definitions in one place).

* contact spell: the probe touches (some point in contact) after at least ``SPELL_GAP`` s
  without contact; a touchdown that flickers within that gap is one spell.
* first contact time and point: the start of the first spell; the point is the centroid of
  the points in contact then [m, body frame].
* later contact times: the starts of the later spells.
* rebound kinetic energy: the kinetic energy (relative to the rotating frame) when the first
  spell ends, i.e. when the probe leaves the surface for at least ``SPELL_GAP`` s [J].
* at rest: from the rest time on, the centre of mass moves slower than ``rest_speed``
  relative to the surface with some point in contact, for at least ``rest_duration`` s; the
  rest point is the contact centroid then.
* drift: how far the probe moved over the ground from its first contact to its rest: the
  horizontal distance (across the radial direction at rest) between the centre of mass at the
  first contact time (interpolated between samples) and at the rest time [m]. Not the distance
  between the contact points: a probe touching down on its rim and falling flat moves its contact
  centroid by up to its radius (1 m) without going anywhere.
* overturned: the chassis' up direction points into the surface (negative dot product with
  the outward normal under the centre of mass) once at rest; without rest, at the end of the
  run if some point is in contact then; None while the probe is still in flight at the end
  (a tumbling hop says nothing about how it will land).
* escape energy at the contact site r: E_esc = -M (U(r) + U_cf(r)), M the probe's mass, U
  the gravitational and U_cf the centrifugal potential. A probe leaving r with relative
  speed v normal to the frame velocity Omega x r has inertial energy
  M (v^2/2 + |Omega x r|^2 / 2 + U) = 1/2 M v^2 - E_esc: it is unbound (two-body energy in
  the inertial frame) once its relative kinetic energy exceeds E_esc. The body's
  non-spherical, rotating field makes this a criterion, not a guarantee; a probe is also
  counted as escaped when it ends the run farther than ``ESCAPE_ALTITUDE`` above the site.
"""

from __future__ import annotations

import dataclasses

import numpy as np

#: seconds without contact that separate two contact spells.
SPELL_GAP = 1.0
#: a probe this far [m] above its first contact site at the end of a run has escaped.
ESCAPE_ALTITUDE = 500.0


@dataclasses.dataclass(frozen=True)
class LandingMetrics:
    """What a landing run measured (None where the run did not get there)."""

    first_contact_time: float | None
    first_contact_point: list | None
    later_contact_times: list
    rebound_kinetic_energy: float | None
    escape_energy: float | None
    escaped: bool
    rest_time: float | None
    rest_point: list | None
    drift: float | None
    overturned: bool | None
    duration: float

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def contact_spells(events: list) -> list[tuple[float, float | None, int, int]]:
    """Group (kind, time, point, kinetic) events into spells: (start, end or None, i_start, i_end)."""
    spells = []
    start = end = None
    i_start = i_end = -1
    for i, (kind, time, _, _) in enumerate(events):
        if kind > 0:
            if start is None:
                start, i_start = time, i
            elif end is not None and time - end >= SPELL_GAP:
                spells.append((start, end, i_start, i_end))
                start, i_start = time, i
            end = None
        else:
            end, i_end = time, i
    if start is not None:
        spells.append((start, end, i_start, i_end))
    return spells


def rest_start(times: np.ndarray, speeds: np.ndarray, contacts: np.ndarray, rest_speed: float,
               rest_duration: float) -> int | None:
    """Index of the first sample that begins a resting spell of ``rest_duration`` s, or None."""
    resting = (speeds < rest_speed) & (contacts > 0)
    start = None
    for i, ok in enumerate(resting):
        if not ok:
            start = None
            continue
        if start is None:
            start = i
        if times[i] - times[start] >= rest_duration:
            return start
    return None


def _overturned(samples: dict, i_rest: int | None) -> bool | None:
    if i_rest is not None:
        return bool(samples["up_dot_normal"][i_rest:].mean() < 0.0)
    if samples["contacts"][-1] > 0:
        return bool(samples["up_dot_normal"][-1] < 0.0)
    return None


def ground_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Distance [m] from ``a`` to ``b`` (3,) across the radial direction at ``b`` (body frame)."""
    up = b / np.linalg.norm(b)
    step = b - a
    return float(np.linalg.norm(step - (step @ up) * up))


def landing_metrics(events, samples, probe_mass, effective_potential, rest_speed, rest_duration) -> LandingMetrics:
    """Compute :class:`LandingMetrics` from events and a dict of sample arrays.

    ``samples`` holds ``time``, ``com`` (n,3), ``com_speed``, ``contacts``, ``contact_point``
    (n,3), ``up_dot_normal``; ``effective_potential(r)`` returns U + U_cf [J/kg] at r.
    """
    spells = contact_spells(events)
    times = samples["time"]
    first_time = first_point = rebound = escape_energy = None
    later = []
    if spells:
        first_time = spells[0][0]
        first_point = np.asarray(events[spells[0][2]][2])
        later = [s[0] for s in spells[1:]]
        if spells[0][1] is not None and (len(spells) > 1 or times[-1] - spells[0][1] >= SPELL_GAP):
            rebound = float(events[spells[0][3]][3])
        escape_energy = float(-probe_mass * effective_potential(first_point))
    i_rest = rest_start(times, samples["com_speed"], samples["contacts"], rest_speed, rest_duration)
    rest_time = rest_point = drift = None
    if i_rest is not None:
        rest_time = float(times[i_rest])
        rest_point = samples["contact_point"][i_rest]
        if first_time is not None:
            drift = ground_distance(np.array([np.interp(first_time, times, samples["com"][:, k]) for k in range(3)]),
                                    samples["com"][i_rest])
    escaped = bool(rebound is not None and rebound > escape_energy)
    if first_point is not None:
        escaped |= bool(np.linalg.norm(samples["com"][-1]) - np.linalg.norm(first_point) > ESCAPE_ALTITUDE)
    return LandingMetrics(
        first_contact_time=first_time,
        first_contact_point=None if first_point is None else first_point.tolist(),
        later_contact_times=later,
        rebound_kinetic_energy=rebound,
        escape_energy=escape_energy,
        escaped=escaped,
        rest_time=rest_time,
        rest_point=None if rest_point is None else np.asarray(rest_point).tolist(),
        drift=drift,
        overturned=_overturned(samples, i_rest),
        duration=float(times[-1]),
    )
