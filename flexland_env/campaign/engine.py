"""Running a campaign's landings: draws, starts, stepping, outcomes; one row per landing.

:func:`run_landings` runs landings ``start .. stop - 1`` of a campaign and returns their rows as a
dict of columns (:func:`columns`). It is the unit of work of every runner (a Ray task, the plain
loop), and landing i's row depends only on the campaign and i (apart from the run columns
:data:`RUN_COLUMNS`).

Stepping (``Campaign.batched``): the landings of a task whose scenes differ at most in their contact section
(``scene.contact.*`` parameters: regolith, restitution, friction) share one batched lander object
(:class:`flexland_env.dynamics.steppers.landers.Landers` by default), each landing with its own contact law
(``Landers.reset``'s ``contact_model``), advanced ``sample_interval`` at a time and sampled after each advance
for the landing metrics; a landing stops at rest (the metrics' rest test met), 500 m above the surface or at
the time limit. Otherwise each landing has its own :class:`flexland_env.dynamics.Simulator`, advanced
``sample_interval`` at a time until its metrics find it at rest or the time limit.

Policy (``controller: policy NAME``): each landing is an episode of the env
(:class:`flexland_env.envs.landing.FlexProbeLanding` with the policy's env settings, the landing's scene and the
campaign's time limit; one env per scene), reset at the landing's release state and site
(``reset(options={"start": ..., "site": ...})``) and flown by the policy (its deterministic action) until the
episode ends; the metrics are the env's.

Outcomes (from :func:`flexland_env.dynamics.metrics.landing_metrics`): ``settled`` (at rest, upright),
``overturned`` (at rest on its back), ``escaped`` (the metrics' escape test), ``time_limit`` (none of these
by the time limit) or ``failure`` (the simulation failed numerically, or the start touches the surface:
``failure`` says why; the landing's metrics are those up to the failure).
"""

from __future__ import annotations

import os
import socket
import sys
import time
from functools import cache

import numpy as np

from ..dynamics import SimulationError, Simulator
from ..dynamics.steppers.landers import READINGS
from ..dynamics.metrics import ESCAPE_ALTITUDE, landing_metrics
from ..dynamics.scene import SceneModel
from ..dynamics.threads import one_blas_thread
from .distributions import unit_design
from .release import landing_site, release_state, site_frame
from .schema import Campaign, load_landers_class

OUTCOMES = ("settled", "overturned", "escaped", "time_limit", "failure")
#: the columns that describe the run rather than the landing: wall and CPU seconds (the process' times over the
#: landing's group, the landings of its task stepped together (see the module docstring), shared equally), the
#: worker process (:func:`worker_name`) and its host.
RUN_COLUMNS = ("wall_s", "cpu_s", "worker", "host")
#: the outcome columns, their types ("f": float64, "b": bool, "i": int64, "s": string) and meaning. Site
#: frame: horizontal coordinates [m] along the site's tangent1 and tangent2, from the site.
OUTCOME_COLUMNS = {
    "outcome": "s", "success": "b", "failure": "s",
    "first_contact_time": "f", "rebound_kinetic_energy": "f", "escape_energy": "f", "escaped": "b",
    "rest_time": "f", "drift": "f", "overturned": "b", "duration": "f", "contact_spells": "i",
    "rest_x": "f", "rest_y": "f", "end_x": "f", "end_y": "f", "distance_from_site": "f",
}


def column_types(campaign: Campaign) -> dict:
    """Every column of a campaign's table and its type code, in order (see :data:`OUTCOME_COLUMNS`)."""
    types = {"landing": "i"}
    types.update({name: "f" if d.numeric else "s" for name, d in campaign.parameters.items()
                  if name.startswith(("site.", "release.", "attitude.", "rate.")) or d.drawn})
    types.update(OUTCOME_COLUMNS)
    types.update({"wall_s": "f", "cpu_s": "f", "worker": "s", "host": "s"})
    return types


def draws(campaign: Campaign, start: int, stop: int) -> list[dict]:
    """The parameter values of landings ``start .. stop - 1`` (every parameter, constants included)."""
    drawn = campaign.drawn
    design = unit_design(campaign.sampling, campaign.seed, drawn, start, stop)
    out = []
    for row in design:
        u = dict(zip(drawn, row))
        out.append({name: d.value(u.get(name, 0.5)) for name, d in campaign.parameters.items()})
    return out


def run_landings(campaign: Campaign, start: int, stop: int) -> dict:
    """Run landings ``start .. stop - 1``; their rows as a dict of column lists (:func:`column_types`).

    BLAS is held to one thread meanwhile: its sums are ordered by its thread count, and a Ray worker
    (one thread) must give the bits that a process with the machine's threads gives."""
    with one_blas_thread():
        return _run_landings(campaign, start, stop)


def _run_landings(campaign: Campaign, start: int, stop: int) -> dict:
    values = draws(campaign, start, stop)
    scene_names = [n for n in campaign.drawn if n.startswith("scene.")]
    # the batched landers step landings of different contact laws together
    grouped = [n for n in scene_names if not (campaign.batched and n.startswith("scene.contact."))]
    groups: dict = {}
    for k, v in enumerate(values):
        groups.setdefault(tuple(repr(v[n]) for n in grouped), []).append(k)
    rows: list = [None] * len(values)
    worker, host = worker_name(), socket.gethostname()
    runner = _run_policy if campaign.policy else _run_batched if campaign.batched else _run_simulated
    for members in groups.values():
        began, cpu = time.perf_counter(), time.process_time()
        scenes = [{n: values[k][n] for n in scene_names} for k in members]
        outcomes = runner(campaign, scenes, [values[k] for k in members])
        wall = (time.perf_counter() - began) / len(members)
        cpu = (time.process_time() - cpu) / len(members)
        for k, outcome in zip(members, outcomes):
            rows[k] = {"landing": start + k, **values[k], **outcome, "wall_s": wall, "cpu_s": cpu, "worker": worker,
                       "host": host}
    types = column_types(campaign)
    return {name: [_typed(row[name], kind) for row in rows] for name, kind in types.items()}


def worker_name() -> str:
    """This process: ``<Ray node id, first 8 digits>:<pid>`` in a Ray worker, else its pid."""
    ray = sys.modules.get("ray")
    if ray is not None and ray.is_initialized():
        return f"{ray.get_runtime_context().get_node_id()[:8]}:{os.getpid()}"
    return str(os.getpid())


def _typed(value, kind: str):
    if value is None:
        return None
    return {"f": float, "i": int, "b": bool, "s": str}[kind](value)


def _start(sim: Simulator, p: dict):
    """The site, its frame and the initial state of parameters ``p`` on ``sim``'s asteroid."""
    surface = sim.asteroid.surface
    site = landing_site(surface, sim.asteroid.site, p["site.angle"], p["site.azimuth"])
    frame = site_frame(surface, site)
    return site, frame, release_state(p, site, frame)


def _outcome(campaign: Campaign, metrics, site, frame, end_com, failure: str | None) -> dict:
    """A landing's outcome columns from its landing metrics, site, site frame and last centre of mass."""
    def plane(point):
        return None if point is None else frame[:2] @ (np.asarray(point) - site)

    rest, end = plane(metrics.rest_point), plane(end_com)
    if failure is not None:
        outcome = "failure"
    elif metrics.rest_time is not None:
        outcome = "overturned" if metrics.overturned else "settled"
    else:
        outcome = "escaped" if metrics.escaped else "time_limit"
    where = rest if outcome in ("settled", "overturned") else end
    distance = float(np.hypot(*where))
    radius = campaign.outcomes["success_radius"]
    spells = 0 if metrics.first_contact_time is None else 1 + len(metrics.later_contact_times)
    return {"outcome": outcome, "failure": failure,
            "success": outcome == "settled" and (radius is None or distance <= radius),
            "first_contact_time": metrics.first_contact_time, "rebound_kinetic_energy": metrics.rebound_kinetic_energy,
            "escape_energy": metrics.escape_energy, "escaped": metrics.escaped, "rest_time": metrics.rest_time,
            "drift": metrics.drift, "overturned": metrics.overturned, "duration": metrics.duration,
            "contact_spells": spells, "rest_x": None if rest is None else rest[0],
            "rest_y": None if rest is None else rest[1], "end_x": end[0], "end_y": end[1],
            "distance_from_site": distance}


def _run_batched(campaign: Campaign, scene_values: list[dict], params: list[dict]) -> list[dict]:
    """The landings of parameters ``params`` and scene parameters ``scene_values`` (differing at most in the contact
    section) on one batched lander object (see the module docstring)."""
    scenes = [campaign.load_scene(v) for v in scene_values]
    scene = scenes[0]
    sim = Simulator(scene)
    landers = load_landers_class(campaign.landers_class)(sim.model, len(params), threads=1)
    n = len(params)
    sites, frames = np.zeros((n, 3)), np.zeros((n, 3, 3))
    failure: list = [None] * n
    for i, p in enumerate(params):
        sites[i], frames[i], initial = _start(sim, p)
        sim.reset_state(initial)  # the simulator tells whether the start touches the surface
        if sim.work.in_contact.any():
            failure[i] = "the release state touches the surface"
        landers.reset(i, initial, None if scenes[i] == scene else SceneModel(scenes[i]))
    columns = {"com": READINGS["com"], "com_speed": READINGS["speed"], "contacts": READINGS["contacts"],
               "contact_point": READINGS["contact_point"], "up_dot_normal": READINGS["up_dot_normal"]}
    n_steps = int(np.ceil(campaign.time_limit / campaign.sample_interval - 1e-9))
    samples = np.zeros((n, n_steps + 1, 1 + landers.readings.shape[1]))
    n_samples = np.zeros(n, dtype=np.int64)
    events: list = [[] for _ in range(n)]
    rest_speed, rest_duration = scene.simulation.rest_speed, scene.simulation.rest_duration
    rest_since = np.full(n, np.nan)
    active = np.array([f is None for f in failure])

    def sample(rows):
        landers.read(rows, frames, sites)
        samples[rows, n_samples[rows], 0] = landers.time[rows]
        samples[rows, n_samples[rows], 1:] = landers.readings[rows]
        n_samples[rows] += 1

    sample(np.arange(n))
    for step in range(1, n_steps + 1):
        rows = np.flatnonzero(active)
        if rows.size == 0:
            break
        until = min(step * campaign.sample_interval, campaign.time_limit)
        new = landers.advance(until, active=active)
        for i in rows:
            events[i] += new[i]
            error = landers.failure(i)
            if error is not None:
                failure[i], active[i] = error.reason, False
        rows = rows[active[rows]]
        sample(rows)
        now = landers.time[rows]
        reading = landers.readings[rows]
        resting = (reading[:, READINGS["speed"]] < rest_speed) & (reading[:, READINGS["contacts"]] > 0)
        since = np.where(resting, np.where(np.isnan(rest_since[rows]), now, rest_since[rows]), np.nan)
        rest_since[rows] = since
        done = (resting & (now - since >= rest_duration)) | (reading[:, READINGS["height"]] > ESCAPE_ALTITUDE)
        active[rows[done]] = False
    out = []
    for i in range(n):
        taken = samples[i, :n_samples[i]]
        readings = taken[:, 1:]
        arrays = {name: readings[:, c] for name, c in columns.items() if name != "time"}
        arrays["time"] = taken[:, 0]
        arrays["contacts"] = arrays["contacts"].astype(np.int64)
        metrics = landing_metrics(events[i], arrays, landers.mass, sim.effective_potential, rest_speed, rest_duration)
        out.append(_outcome(campaign, metrics, sites[i], frames[i], arrays["com"][-1], failure[i]))
    return out


def _run_simulated(campaign: Campaign, scene_values: list[dict], params: list[dict]) -> list[dict]:
    """The landings of parameters ``params`` and scene parameters ``scene_values``, each on its own simulator (see
    the module docstring)."""
    out = []
    for values, p in zip(scene_values, params):
        sim = Simulator(campaign.load_scene(values))
        site, frame, initial = _start(sim, p)
        sim.reset_state(initial)
        failure = "the release state touches the surface" if sim.work.in_contact.any() else None
        step = 0
        while failure is None and sim.state.time < campaign.time_limit - 1e-9:
            step += 1
            try:
                sim.advance(min(step * campaign.sample_interval, campaign.time_limit))
            except SimulationError as error:
                failure = error.reason
                break
            if sim.metrics().rest_time is not None:
                break
        out.append(_outcome(campaign, sim.metrics(), site, frame, sim.centre_of_mass()[0], failure))
    return out


@cache
def _policy(name: str):
    """The policy ``name`` (:class:`agents.evaluate.Policy`), loaded once per process (it is only read)."""
    from agents.evaluate import Policy

    return Policy(name)


def _run_policy(campaign: Campaign, scene_values: list[dict], params: list[dict]) -> list[dict]:
    """The landings of parameters ``params`` and scene parameters ``scene_values``, each an episode of the env flown by
    the campaign's policy (see the module docstring)."""
    from ..envs.landing import FlexProbeLanding

    policy = _policy(campaign.policy)
    base = policy.config.env.kwargs()
    envs: dict = {}
    out = []
    for values, p in zip(scene_values, params):
        key = repr(sorted(values.items()))
        if key not in envs:
            scene = {f"scene.{k}": v for k, v in campaign.scene_overrides(values).items()}
            file = {} if campaign.scene_file is None else {"scene_file": campaign.scene_file}
            envs[key] = FlexProbeLanding(config=base["config"], overrides={**base["overrides"], **scene, **file,
                                                                           "time_limit": campaign.time_limit})
        env = envs[key]
        sim = env.sim
        site, frame, initial = _start(sim, p)
        sim.reset_state(initial)  # the simulator tells whether the start touches the surface
        if sim.work.in_contact.any():
            out.append(_outcome(campaign, sim.metrics(), site, frame, sim.centre_of_mass()[0],
                                "the release state touches the surface"))
            continue
        observation, _ = env.reset(options={"start": initial, "site": site})
        while True:
            observation, _, terminated, truncated, info = env.step(policy(observation))
            if terminated or truncated:
                break
        out.append(_outcome(campaign, env.metrics(), site, frame, env.sim.centre_of_mass()[0], info.get("failure")))
    for env in envs.values():
        env.close()
    return out
