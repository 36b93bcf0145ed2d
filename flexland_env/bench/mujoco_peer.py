"""A peer: the same probe dropped on a plane in MuJoCo flex and in flexland, timed in one run.

The scene (``PEER``): the default chassis (2 m disk, 2 cm, 44 kg, 1 MPa, Poisson 0.4) with its three rigid steel
blocks (74/3 kg each, 0.6 m from the centre, 120 degrees apart, each bound rigidly to the chassis vertices on
and inside its footprint), friction 0.5, uniform gravity 7.8e-5 m/s^2 towards the plane, no spin; the chassis
centre released 0.3 m above the plane at (0.1, 0.1, -0.5) m/s in the probe frame (x towards block 0, z up);
2 s simulated. Both sides use flexland's chassis mesh at ``--edges`` (the same vertices, triangles and lumped
masses), so the two models differ only in their physics (docs/BENCHMARKS.md, "A peer: MuJoCo flex").

MuJoCo side (:func:`mujoco_xml`): one ``flex`` of ``dim="2"`` over that mesh, ``elastic2d="both"`` (membrane and
bending), Young, Poisson and thickness as flexland's; a chassis vertex off the footprints is a body of three
slide joints carrying its lumped chassis mass, a footprint vertex is a vertex of its block's body (a free body:
the steel cylinder plus the chassis mass of its footprint vertices), so the blocks are attached exactly; the
vertices collide with the plane as spheres of half the thickness, the blocks as their steel cylinders; the
Euler integrator (semi-implicit, as flexland's kick-drift; ``--integrator discrete``: MuJoCo 4's discrete-time
integrator, implicit in the flex elasticity and damping). Damping: MuJoCo's flex ``damping`` is a Rayleigh
coefficient [s] that scales the elastic stiffness into the damping matrix, the same form as flexland's
Kelvin-Voigt law (viscous stress = loss time * C : strain rate), so flexland's loss time maps onto it one to one
(15.9 ms for the elastomer); MuJoCo's own default is 0 (undamped), and each case runs both sides at the same
damping. Contact: MuJoCo's soft constraints with ``solref = (--timeconst, damping ratio)``, the
damping ratio (``--dampratio``, default the one of a linear spring-dashpot whose restitution is flexland's
``contact.restitution``, 0.3) so that both sides bounce alike.

For each edge and damping, :func:`stable_step` bisects MuJoCo's largest stable step (:func:`mujoco_stable`: no
NaN, no MuJoCo warning, the kinetic energy never above ``ENERGY_BOUND`` times the energy put in, over the 2 s);
flexland runs the full model (``probe.model: flexible``) with the default scene's integrator settings (half its
stable-step estimate, fast path on), and with the fast path off; ``--set`` changes its scene further. After one
untimed warm-up run each, the flexland runs and MuJoCo's alternate ``--repeats`` times; medians of the
CPU seconds (``time.process_time``), the real-time factor (simulated over CPU seconds) and their ratio. The
first-rebound kinetic energy is the kinetic energy when the first contact spell ends, on both sides from the
per-step contact events with flexland's spell definition (:func:`flexland_env.dynamics.metrics.contact_spells`).

MuJoCo is a benchmark extra: ``pip install 'flexland-env[bench]'``.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import os
import statistics
import time

import numpy as np
from tqdm import tqdm

from flexland_env.cli.common import UsageError, add_set
from flexland_env.config import load_scene, parse_set
from flexland_env.contact import ContactParameters
from flexland_env.dynamics import Simulator
from flexland_env.dynamics.metrics import contact_spells
from flexland_env.dynamics.scenarios import flat_drop
from flexland_env.probe.chassis import Chassis, make_chassis
from flexland_env.probe.materials import PRESETS
from flexland_env.rotations import rotation_matrix

#: the optional dependency group (pyproject.toml) that installs MuJoCo.
EXTRA = "bench"


@dataclasses.dataclass(frozen=True)
class PeerScene:
    """The peer benchmark's scene (SI units): what both sides share beyond the chassis mesh.

    height [m] of the chassis mid-surface's centre above the plane; velocity [m/s] in the probe frame (x towards
    block 0, z up, the plane normal); gravity [m/s^2] towards the plane; friction coefficient; duration [s].
    """

    height: float = 0.3
    velocity: tuple = (0.1, 0.1, -0.5)
    gravity: float = 7.8e-5
    friction: float = 0.5
    duration: float = 2.0


PEER = PeerScene()
#: flexland's silicone chassis, whose elastic constants and loss time both sides use.
SILICONE = PRESETS["silicone_rubber"]
#: in a stable run the kinetic energy stays below this many times the energy put in (the initial kinetic energy
#: plus the gravitational energy of the drop): a passive model can only lose energy; the margin is for the
#: soft contacts' stored energy.
ENERGY_BOUND = 1.05
#: MuJoCo integrators the benchmark offers: semi-implicit Euler (as flexland's kick-drift) and MuJoCo 4's
#: ``discrete``, implicit in the flex elasticity and damping.
INTEGRATORS = ("Euler", "discrete")
#: stability checks per simulated second of a MuJoCo run.
CHECKS_PER_SECOND = 100


def steps_over(duration: float, dt: float) -> int:
    """Steps of ``dt`` [s] that cover ``duration`` [s] (the last one may end past it)."""
    return max(1, math.ceil(duration / dt - 1e-9))


def require_mujoco():
    """The ``mujoco`` module, or an ImportError naming the extra that installs it."""
    try:
        import mujoco
    except ImportError:
        raise ImportError(f"flexland bench mujoco needs MuJoCo, a benchmark extra: pip install 'flexland-env[{EXTRA}]'"
                          " (or pip install 'mujoco>=4.2,<5')") from None
    return mujoco


def restitution_damping_ratio(restitution: float) -> float:
    """Damping ratio of a linear spring-dashpot whose restitution over one half period of its damped oscillation
    is ``restitution``: zeta = -ln e / sqrt(pi^2 + ln^2 e) (MuJoCo's contact ``solref`` damping ratio that bounces
    as flexland's ``contact.restitution``, to within the difference of the two contact models)."""
    if not 0.0 < restitution <= 1.0:
        raise ValueError(f"restitution = {restitution!r} is outside the allowed range (0, 1]")
    log = math.log(restitution)
    return -log / math.sqrt(math.pi**2 + log**2)


def _block_inertial(chassis: Chassis, block: int) -> tuple[np.ndarray, float, np.ndarray]:
    """Centre of mass [m, block-centre frame], mass [kg] and inertia about it [kg m^2] (3, 3) of block ``block``'s
    body: its steel cylinder and the chassis mass of its footprint vertices."""
    offsets = chassis.vertices[chassis.block_vertices[block]] - chassis.block_centres[block]
    masses = chassis.chassis_masses[chassis.block_vertices[block]]
    cylinder = chassis.block_masses[block]
    total = cylinder + masses.sum()
    com = (masses[:, None] * offsets).sum(axis=0) / total
    inertia = chassis.block_inertia.copy()
    for m, r in zip(masses, offsets, strict=True):
        inertia += m * (r @ r * np.eye(3) - np.outer(r, r))
    inertia -= total * (com @ com * np.eye(3) - np.outer(com, com))
    return com, total, inertia


def _numbers(values) -> str:
    """``values`` flattened as MJCF's space-separated numbers, to full precision."""
    return " ".join(f"{float(v):.17g}" for v in np.ravel(values))


def mujoco_xml(chassis: Chassis, dt: float, damping: float, timeconst: float, dampratio: float,
               integrator: str = "Euler", scene: PeerScene = PEER) -> str:
    """The MJCF of the peer scene over ``chassis``' mesh (module docstring): step ``dt`` [s], flex Rayleigh
    ``damping`` [s], contact ``solref = (timeconst [s], dampratio)``, MuJoCo's ``integrator`` (one of
    ``INTEGRATORS``)."""
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator = {integrator!r} is not one of {', '.join(INTEGRATORS)}")
    owner = np.full(len(chassis.vertices), -1)
    for b, footprint in enumerate(chassis.block_vertices):
        owner[footprint] = b
    lift = np.array([0.0, 0.0, scene.height])
    contact = f'friction="{scene.friction} 0.005 0.0001" solref="{timeconst} {dampratio}"'
    bodies, names, local = [], [], []
    for b in range(len(chassis.block_masses)):
        com, mass, inertia = _block_inertial(chassis, b)
        bodies.append(
            f'<body name="block{b}" pos="{_numbers(chassis.block_centres[b] + lift)}"><freejoint/>'
            f'<inertial pos="{_numbers(com)}" mass="{_numbers(mass)}" '
            f'fullinertia="{_numbers(inertia[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]])}"/>'
            f'<geom type="cylinder" size="{chassis.block_radius!r} {0.5 * chassis.block_height!r}" contype="0" '
            f'conaffinity="1" {contact}/></body>')
    for i, p in enumerate(chassis.vertices):
        if owner[i] >= 0:
            names.append(f"block{owner[i]}")
            local.append(p - chassis.block_centres[owner[i]])
            continue
        names.append(f"vertex{i}")
        local.append(np.zeros(3))
        # a point mass on three slide joints: its rotational inertia (which MuJoCo requires) never acts
        bodies.append(f'<body name="vertex{i}" pos="{_numbers(p + lift)}">'
                      f'<inertial pos="0 0 0" mass="{_numbers(chassis.chassis_masses[i])}" '
                      'diaginertia="1e-9 1e-9 1e-9"/>'
                      '<joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 1 0"/>'
                      '<joint type="slide" axis="0 0 1"/></body>')
    return f"""<mujoco model="flexland_peer">
 <option timestep="{dt!r}" integrator="{integrator}" gravity="0 0 {-scene.gravity!r}"/>
 <worldbody>
  <geom name="plane" type="plane" size="100 100 1" contype="1" conaffinity="0" {contact}/>
  {chr(10).join(bodies)}
 </worldbody>
 <deformable>
  <flex name="chassis" dim="2" radius="{0.5 * chassis.thickness!r}" body="{' '.join(names)}"
        vertex="{_numbers(local)}" element="{_numbers(chassis.triangles)}">
   <elasticity young="{SILICONE.young_modulus!r}" poisson="{SILICONE.poisson_ratio!r}" thickness="{chassis.thickness!r}"
               damping="{damping!r}" elastic2d="both"/>
   <contact selfcollide="none" contype="0" conaffinity="1" {contact}/>
  </flex>
 </deformable>
</mujoco>"""


@dataclasses.dataclass
class MujocoPeer:
    """A MuJoCo model of the peer scene and its data at the release (:func:`mujoco_peer`)."""

    model: object
    data: object
    chassis: Chassis
    initial_kinetic: float = 0.0  # [J], set at the release

    def reset(self) -> None:
        """Back to the release: positions, and the velocity ``PEER.velocity`` on every degree of freedom."""
        mujoco = require_mujoco()
        mujoco.mj_resetData(self.model, self.data)
        velocity = np.asarray(PEER.velocity, float)
        for joint in range(self.model.njnt):
            address = self.model.jnt_dofadr[joint]
            if self.model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_FREE:
                self.data.qvel[address:address + 3] = velocity
            else:
                self.data.qvel[address] = velocity @ self.model.jnt_axis[joint]
        mujoco.mj_forward(self.model, self.data)

    def kinetic_energy(self) -> float:
        """Kinetic energy [J] of the state (1/2 v^T M v, MuJoCo's mass matrix)."""
        mujoco = require_mujoco()
        product = np.empty(self.model.nv)
        mujoco.mj_mulM(self.model, self.data, product, self.data.qvel)
        return 0.5 * float(self.data.qvel @ product)

    def energy_in(self) -> float:
        """The energy put in [J]: the initial kinetic energy plus the gravitational energy of the drop to the
        plane (the total mass' fall through ``PEER.height``)."""
        return self.initial_kinetic + float(self.model.body_mass.sum()) * PEER.gravity * PEER.height

    def warnings(self) -> int:
        """How many MuJoCo warnings the run raised (all kinds)."""
        return int(sum(w.number for w in self.data.warning))


def mujoco_peer(edge: float, dt: float, damping: float, timeconst: float, dampratio: float,
                integrator: str = "Euler") -> MujocoPeer:
    """The MuJoCo model of the peer scene over flexland's chassis at ``edge`` [m] (:func:`mujoco_xml`), reset to
    the release."""
    mujoco = require_mujoco()
    chassis = make_chassis(edge)
    model = mujoco.MjModel.from_xml_string(mujoco_xml(chassis, dt, damping, timeconst, dampratio, integrator))
    peer = MujocoPeer(model, mujoco.MjData(model), chassis)
    peer.reset()
    peer.initial_kinetic = peer.kinetic_energy()
    return peer


@contextlib.contextmanager
def quiet_warnings():
    """MuJoCo's warnings kept from standard error and its log file while inside (each still counts in
    ``mjData.warning``, which :func:`mujoco_stable` reads): the stable-step search provokes them on purpose."""
    mujoco = require_mujoco()
    handler = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda message: None)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(handler)


def mujoco_stable(peer: MujocoPeer, duration: float = PEER.duration) -> tuple[bool, str]:
    """Run ``peer`` from its release for ``duration`` [s] at its step, checking ``CHECKS_PER_SECOND`` times a
    second; (stable, why not): NaN or infinite state, a MuJoCo warning (a diverging acceleration resets the
    state), or a kinetic energy above ``ENERGY_BOUND`` times the energy put in."""
    mujoco = require_mujoco()
    peer.reset()
    dt = peer.model.opt.timestep
    steps = steps_over(duration, dt)
    chunk = max(1, int(round(1.0 / (CHECKS_PER_SECOND * dt))))
    bound = ENERGY_BOUND * peer.energy_in()
    done = 0
    while done < steps:
        n = min(chunk, steps - done)
        with quiet_warnings():
            mujoco.mj_step(peer.model, peer.data, nstep=n)
        done += n
        t = done * dt
        if not (np.isfinite(peer.data.qpos).all() and np.isfinite(peer.data.qvel).all()):
            return False, f"not finite at {t:.4g} s"
        if peer.warnings():
            return False, f"MuJoCo warning by {t:.4g} s"
        kinetic = peer.kinetic_energy()
        if kinetic > bound:
            return False, f"kinetic energy {kinetic:.4g} J above {bound:.4g} J at {t:.4g} s"
    return True, ""


def stable_step(edge: float, damping: float, timeconst: float, dampratio: float, high: float = 1e-2,
                tolerance: float = 0.02, duration: float = PEER.duration, smallest: float = 1e-7,
                integrator: str = "Euler") -> dict:
    """MuJoCo's largest stable step [s] on the peer scene at ``edge`` [m] and flex ``damping`` [s]
    (:func:`mujoco_stable` over ``duration``): halved from ``high`` until stable, then bisected geometrically
    between that step and twice it to a relative ``tolerance``; assumes one stability boundary (stable below,
    unstable above). Returns the step, the smallest unstable step tried and why it failed."""
    def trial(dt):
        return mujoco_stable(mujoco_peer(edge, dt, damping, timeconst, dampratio, integrator), duration)

    low, why = high, ""
    ok, reason = trial(low)
    if ok:
        return {"dt": high, "unstable_dt": None, "failure": "stable up to the search's upper end"}
    while not ok:
        high, why, low = low, reason, 0.5 * low
        if low < smallest:
            raise RuntimeError(f"MuJoCo is unstable on the peer scene at edge {edge} m even at dt = {low:.3g} s: {why}")
        ok, reason = trial(low)
    while high / low > 1.0 + tolerance:
        middle = math.sqrt(low * high)
        ok, reason = trial(middle)
        if ok:
            low = middle
        else:
            high, why = middle, reason
    return {"dt": low, "unstable_dt": high, "failure": why}


def observe_mujoco(peer: MujocoPeer, duration: float = PEER.duration) -> dict:
    """Run ``peer`` from its release step by step for ``duration`` [s], recording the contact events as flexland
    does (kind 1: the first contact after none, 0: the last contact ends; time, None, kinetic energy); the first
    rebound's kinetic energy (:func:`first_rebound`) and the final centre of mass' velocity [m/s]."""
    mujoco = require_mujoco()
    peer.reset()
    dt = peer.model.opt.timestep
    events, touching = [], False
    for k in range(steps_over(duration, dt)):
        mujoco.mj_step(peer.model, peer.data)
        now = peer.data.ncon > 0
        if now != touching:
            events.append((1 if now else 0, (k + 1) * dt, None, peer.kinetic_energy()))
            touching = now
    mujoco.mj_subtreeVel(peer.model, peer.data)
    velocity = peer.data.subtree_linvel[0]  # the world's subtree: the whole probe
    return {"first_rebound_kinetic_energy": first_rebound(events), "com_velocity": velocity.tolist(),
            "com_normal_velocity": float(velocity[2]), "contact_events": len(events)}


def first_rebound(events: list) -> float | None:
    """Kinetic energy [J] when the first contact spell of ``events`` ((kind, time, point, kinetic) tuples, kind
    > 0 a touchdown) ends (:func:`~flexland_env.dynamics.metrics.contact_spells`); None while it lasts."""
    spells = contact_spells(events)
    if not spells or spells[0][1] is None:
        return None
    return float(events[spells[0][3]][3])


def flexland_overrides(edge: float, scene: PeerScene = PEER) -> dict:
    """Dotted scene overrides of the peer scene in flexland at ``edge`` [m]: the default scene's full model on
    the plane at the site (:func:`~flexland_env.dynamics.scenarios.flat_drop`), its uniform gravity set to
    ``scene.gravity`` along the plane's normal, no spin, ``contact.friction`` ``scene.friction``, the release
    velocity turned from the probe frame by the drop's attitude."""
    base = {"probe.model": "flexible", "probe.edge_length": edge, "probe.material": SILICONE.name,
            "contact.friction": scene.friction, "asteroid.rotation_period": 1e15}
    drop = flat_drop(base, scene.height, 0.0)
    turn = rotation_matrix(np.asarray(drop["initial.attitude"]))
    normal = turn[:, 2]
    return {**base, **drop, "asteroid.gravity.uniform_acceleration": list(-scene.gravity * normal),
            "initial.velocity": list(turn @ np.asarray(scene.velocity, float))}


def _flexland_run(overrides: dict, duration: float) -> tuple[float, Simulator]:
    """A new simulator of ``overrides`` run for ``duration`` [s]; its CPU seconds and the simulator."""
    sim = Simulator(load_scene(None, overrides))
    cpu = time.process_time()
    sim.run(duration)
    return time.process_time() - cpu, sim


def _mujoco_run(peer: MujocoPeer, duration: float) -> float:
    """CPU seconds of ``peer``'s run from its release for ``duration`` [s], stepped in C."""
    mujoco = require_mujoco()
    peer.reset()
    steps = steps_over(duration, peer.model.opt.timestep)
    cpu = time.process_time()
    mujoco.mj_step(peer.model, peer.data, nstep=steps)
    return time.process_time() - cpu


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--edges", type=float, nargs="+", default=[0.3, 0.15],
                        help="chassis edge lengths [m] (0.3 m: 55 vertices, 0.15 m: 179)")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs of each side, alternating; medians")
    parser.add_argument("--timeconst", type=float, default=0.02, help="MuJoCo contact solref time constant [s], "
                        "as MuJoCo's own")
    parser.add_argument("--dampratio", type=float, default=None, help="MuJoCo contact solref damping ratio "
                        "(default: the spring-dashpot ratio of flexland's restitution, 0.358; MuJoCo's own is 1)")
    parser.add_argument("--tolerance", type=float, default=0.02, help="relative width of the stable-step bisection")
    add_set(parser, "flexland scene (on top of the peer scene; MuJoCo's side is unchanged)", "probe.midedge=average")
    parser.add_argument("--integrator", choices=INTEGRATORS, default="Euler", help="MuJoCo's integrator")
    parser.add_argument("--fine-dt", type=float, default=1e-4,
                        help="MuJoCo step [s] of the untimed run whose rebound is the step-converged reference")
    parser.add_argument("--mujoco-dt", type=float, default=None,
                        help="MuJoCo's step [s] instead of its bisected stable step (then no bisection)")


def _check(args: argparse.Namespace) -> None:
    """A :class:`UsageError` naming the first option out of its range."""
    for edge in args.edges:
        if not 0.02 <= edge <= 0.5:
            raise UsageError(f"--edges {edge!r} is outside the allowed range [0.02, 0.5] m")
    if args.repeats < 1:
        raise UsageError(f"--repeats {args.repeats!r} is outside the allowed range [1, inf)")
    for name, value in (("--timeconst", args.timeconst), ("--tolerance", args.tolerance)):
        if not value > 0.0:
            raise UsageError(f"{name} {value!r} is outside the allowed range (0, inf)")
    if args.dampratio is not None and not args.dampratio > 0.0:
        raise UsageError(f"--dampratio {args.dampratio!r} is outside the allowed range (0, inf)")
    if not args.fine_dt > 0.0:
        raise UsageError(f"--fine-dt {args.fine_dt!r} is outside the allowed range (0, inf)")
    if args.mujoco_dt is not None and not args.mujoco_dt > 0.0:
        raise UsageError(f"--mujoco-dt {args.mujoco_dt!r} is outside the allowed range (0, inf)")


def _flexland_summary(sim: Simulator, cpus: list, attitude) -> dict:
    """flexland's figures of ``sim`` (one run of the peer scene) with the CPU seconds ``cpus`` of its repeats;
    velocities in the probe frame (``attitude`` the drop's)."""
    com_velocity = rotation_matrix(np.asarray(attitude)).T @ sim.centre_of_mass()[1]
    cpu = statistics.median(cpus)
    return {"dt": sim.dt, "stability": sim.stability, "steps": sim.integrator.steps, "fast_path_s": sim.flight_time,
            "cpu_s": cpu,
            "us_per_step": cpu / max(sim.integrator.steps, 1) * 1e6, "real_time_factor": PEER.duration / cpu,
            "first_rebound_kinetic_energy": first_rebound(sim.events), "com_velocity": com_velocity.tolist(),
            "com_normal_velocity": float(com_velocity[2])}


def run(args: argparse.Namespace) -> dict:
    _check(args)
    try:
        mujoco = require_mujoco()
    except ImportError as missing:
        raise UsageError(str(missing)) from None
    dampratio = args.dampratio or restitution_damping_ratio(ContactParameters().restitution)
    extra = parse_set(args.set)
    load_scene(None, {**flexland_overrides(args.edges[0]), **extra})  # a wrong field fails here, naming it
    dampings = {"mujoco_default": 0.0, "flexland": SILICONE.loss_time}
    out: dict = {"mujoco_version": mujoco.__version__, "scene": dataclasses.asdict(PEER),
                 "times": "CPU seconds (time.process_time), medians", "repeats": args.repeats,
                 "load_average_1min_start": os.getloadavg()[0], "mujoco_solref": [args.timeconst, dampratio],
                 "mujoco_integrator": args.integrator, "flexland_set": extra,
                 "cases": []}
    cases = [(edge, name) for edge in args.edges for name in dampings]
    for edge, name in tqdm(cases, desc="cases"):
        damping = dampings[name]
        sides = {"flexland": {**flexland_overrides(edge), "probe.loss_time": damping, **extra}}
        sides["flexland_fast_path_off"] = {**sides["flexland"], "integrator.fast_flight": False}
        mujoco_side = (damping, args.timeconst, dampratio, args.integrator)
        search = ({"dt": args.mujoco_dt, "unstable_dt": None, "failure": "step given"} if args.mujoco_dt
                  else stable_step(edge, *mujoco_side[:3], tolerance=args.tolerance, integrator=args.integrator))
        peer = mujoco_peer(edge, search["dt"], *mujoco_side)
        observed = observe_mujoco(peer)
        fine = observe_mujoco(mujoco_peer(edge, args.fine_dt, *mujoco_side))
        for overrides in sides.values():  # warm-up: compiles
            _flexland_run(overrides, PEER.duration)
        _mujoco_run(peer, PEER.duration)
        cpus: dict = {key: [] for key in (*sides, "mujoco")}
        sims = {}
        for _ in range(args.repeats):
            for key, overrides in sides.items():
                cpu, sims[key] = _flexland_run(overrides, PEER.duration)
                cpus[key].append(cpu)
            cpus["mujoco"].append(_mujoco_run(peer, PEER.duration))
        steps = steps_over(PEER.duration, search["dt"])
        mj_cpu = statistics.median(cpus["mujoco"])
        case = {"edge_length": edge, "vertices": int(peer.model.nflexvert), "damping": name, "loss_time_s": damping,
                "mujoco": {"dt": search["dt"], "unstable_dt": search["unstable_dt"],
                           "instability": search["failure"], "steps": steps, "cpu_s": mj_cpu,
                           "us_per_step": mj_cpu / steps * 1e6, "real_time_factor": PEER.duration / mj_cpu,
                           "total_mass": float(peer.model.body_mass.sum()), **observed, "fine_dt": args.fine_dt,
                           "fine_first_rebound_kinetic_energy": fine["first_rebound_kinetic_energy"],
                           "fine_com_normal_velocity": fine["com_normal_velocity"]}}
        for key, overrides in sides.items():
            case[key] = _flexland_summary(sims[key], cpus[key], overrides["initial.attitude"])
            case[f"rtf_ratio_{key}_over_mujoco"] = case[key]["real_time_factor"] / case["mujoco"]["real_time_factor"]
        out["cases"].append(case)
    out["load_average_1min_end"] = os.getloadavg()[0]
    return out
