"""Contact of a mass point with the asteroid surface (paper Eq. 13-15).

Sign conventions: the penetration depth ``d`` is positive INSIDE the surface (the paper writes
the test with its sign flipped); ``n`` is the outward unit surface normal; velocities are
relative to the asteroid, in the body frame. All quantities SI.

Normal force (Eq. 13, linear spring-dashpot, never adhesive)::

    N = max(0, K_n d + C_n d_dot)   while d > 0,   d_dot = -v . n   [N]

``K_n`` [N/m] comes from Hertz (Eq. 14). The printed Eq. 14, K_n = 4/3 kappa* E* with
kappa* = (1/R1 + 1/R2)^(-1/2), has units N/m^1.5: it is the Hertz constant of
F = K d^(3/2). The paper nevertheless uses the linear law of Eq. 13, so we take Hertz's secant
stiffness at a reference penetration d_ref: K_n = 4/3 E* sqrt(R* d_ref) with
R* = (1/R1 + 1/R2)^-1, R1 the local radius of curvature of the surface and R2 the mass
point's radius.

``C_n`` comes from the restitution coefficient e. The paper's
C_n = -2 ln(e) sqrt(K_n m / (pi^2 + ln(e)^2)) is exact for a spring-dashpot that may pull
(adhesion) until d returns to 0. A surface cannot pull, so the force is clipped at zero and
the point leaves while still slightly inside; with the paper's C_n the rebound would then be
faster than e. We solve instead for the damping ratio zeta that gives exactly e for the
clipped law (:func:`damping_ratio_for_restitution`), C_n = 2 zeta sqrt(K_n m).

Tangential force (Eq. 15, stick-slip): an elastic tangential spring s [m] (the integral of
the tangential velocity since first contact, kept in the asteroid frame and turned into the
current tangent plane each step) gives f = -(K_t s + C_t v_t) while |K_t s + C_t v_t| <= mu N
(stick). Beyond it the point slips with the Coulomb force mu N and the spring stops stretching
(elastic-perfectly-plastic, as in Cundall & Strack 1979, written as a rate so the spring is an
ordinary state variable for every integrator, RK45 included). The spring is reset when the
contact ends.

Contact law over the chassis (``law``). A mass point stands for a piece of the chassis surface: its lumped
vertex area a_i [m^2] (a third of its triangles' areas; on a block's footprint, whose contact is the block's
flat bottom, the bottom's area pi r_b^2 shared over the footprint's vertices by their lumped areas, the rest
of the mesh's area over the other vertices, :func:`flexland_env.probe.model.contact_areas`). With ``law:
per_point`` every contact point has the Hertz spring of the 0.02 m point, K_i = K_n, so a patch of n points
touching has n K_n: the patch's stiffness, damping and friction grow with the number of points the mesh puts
in it. With ``law: area`` (the default) the contact is a pressure law p = kappa d (plus its dashpot) over the
chassis surface, each point weighted by its area share::

    K_i = kappa a_i,   kappa = K_n / A_ref   [N/m^3],   K_t,i = ratio K_i,   C_i = 2 zeta sqrt(K_i m_i)

``A_ref`` (``reference_area``) is the chassis area one Hertz point stands for: 9.0e-3 m^2, the mean lumped
vertex area of the default chassis mesh (the 0.1 m mesh's 3.136 m^2 over its 348 vertices, 9.01e-3 m^2), so that
at the default mesh the area law gives the per-point law's stiffness over the silicone chassis (within 2.2%).
The footprints differ: the mesh conforms to them and puts 10 vertices on each bottom of pi r_b^2 = 7.85 A_ref,
so there the per-point law's patch is 10 / 7.85 = 1.27 times the area law's. On a plane, for the silicone
chassis kappa = 4/3 E* sqrt(R2 d_ref) / A_ref = 7.8e5 N/m^3 with E* = 1.18 MPa; for the steel footprints,
E* = 107 MPa, 7.1e7 N/m^3. The per-point law has no
mesh-converged answer to match (its patches stiffen with the mesh); under the area law the contact's own
stiffness and damping no longer change with the mesh, though the chassis' deformation under the blocks still
does (a flat drop's first rebound 0.546 J at 0.1 m edges, 0.564 J at 0.07 m; per point 0.537 and 0.618 J;
docs/DYNAMICS.md, contact section). On every mesh a patch keeps the stiffness kappa sum a_i (a block's
footprint kappa pi r_b^2). The damper's mass m_i is proportional to the point's mass share (its own lumped
mass, which on one material is proportional to a_i; for the footprint of a rigid block the block's mass shared
in proportion to a_i), so each patch keeps the damping ratio zeta and rebounds with the set restitution
whatever its mesh. The tangential springs K_t,i = ratio K_i and the Coulomb caps mu N_i follow the normal
forces, so a patch's friction does not depend on its mesh either.

Damper mass (``damping_mass``): ``shared`` (the default) lets a rigid block's footprint points' dampers act
on the block's mass shared over the footprint (and the rigid rung share the whole probe's mass over the points
pressed, in proportion to their stiffness), so that a landing on a block rebounds with the set restitution;
``point`` takes each contact point's own lumped mass, the chassis' plus its share of the block lumped on the
footprint vertices (the paper's Eq. 14 literally, m the mass point's mass).
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

from numba import njit
from scipy.optimize import brentq

#: the contact laws over the chassis (module docstring): per unit area (a pressure law) or per mass point.
CONTACT_LAWS = ("area", "per_point")
#: the masses the contact dampers act on (module docstring): the block's or probe's shared, or each point's own.
DAMPING_MASSES = ("shared", "point")


@dataclass(frozen=True)
class ContactParameters:
    """Contact constants the paper leaves open, in one place (SI units).

    Defaults and where they come from:

    * ``regolith_young_modulus`` 1e8 Pa and ``regolith_poisson_ratio`` 0.25: a loose granular
      regolith's effective modulus is of order 10-100 MPa at low confinement (soil-mechanics
      range for loose sand); Bennu's surface is weaker still (OSIRIS-REx TAG, Lauretta et al.
      2022), so contact is governed by the softer partner for rubber chassis anyway.
    * ``restitution`` 0.3: low-speed impacts into granular beds dissipate most energy; MASCOT's
      bounces on Ryugu and Philae's first touchdown gave normal restitution of order 0.1-0.6.
    * ``friction`` 0.6: regolith angle of repose about 30-35 degrees (tan ~ 0.6-0.7).
    * ``point_radius`` 0.02 m: the mass point stands for a patch of the 2 cm chassis.
    * ``reference_penetration`` 1e-3 m: where the Hertz secant stiffness is taken.
    * ``tangential_stiffness_ratio`` K_t / K_n = 2 (1 - nu) / (2 - nu) (Mindlin 1949) for
      nu = 0.25, about 0.857; ``tangential_damping_ratio`` C_t / C_n, 1.
    * ``law`` ``area`` (one of :data:`CONTACT_LAWS`): each point's springs and dashpot weighted by its share of
      the chassis surface, ``reference_area`` 9.0e-3 m^2 the area one Hertz point stands for (module docstring).
    * ``damping_mass`` ``shared`` (one of :data:`DAMPING_MASSES`): the mass the dampers act on (module docstring).
    """

    regolith_young_modulus: float = 1.0e8
    regolith_poisson_ratio: float = 0.25
    restitution: float = 0.3
    friction: float = 0.6
    point_radius: float = 0.02
    reference_penetration: float = 1.0e-3
    tangential_stiffness_ratio: float = 2.0 * (1.0 - 0.25) / (2.0 - 0.25)
    tangential_damping_ratio: float = 1.0
    law: str = "area"
    reference_area: float = 9.0e-3
    damping_mass: str = "shared"

    def __post_init__(self) -> None:
        for name, choices in (("law", CONTACT_LAWS), ("damping_mass", DAMPING_MASSES)):
            value = getattr(self, name)
            if value not in choices:
                raise ValueError(f"contact.{name}={value!r}: must be one of {', '.join(choices)}")
        checks = {
            "regolith_young_modulus": (self.regolith_young_modulus > 0, "> 0"),
            "regolith_poisson_ratio": (-1.0 < self.regolith_poisson_ratio < 0.5, "in (-1, 0.5)"),
            "restitution": (0.0 < self.restitution <= 1.0, "in (0, 1]"),
            "friction": (self.friction >= 0.0, ">= 0"),
            "point_radius": (self.point_radius > 0, "> 0"),
            "reference_penetration": (self.reference_penetration > 0, "> 0"),
            "tangential_stiffness_ratio": (self.tangential_stiffness_ratio > 0, "> 0"),
            "tangential_damping_ratio": (self.tangential_damping_ratio >= 0, ">= 0"),
            "reference_area": (self.reference_area > 0, "> 0 m^2"),
        }
        for name, (ok, allowed) in checks.items():
            value = getattr(self, name)
            if not (ok and math.isfinite(value)):
                raise ValueError(f"contact.{name}={value!r}: must be {allowed}")

    @property
    def damping_ratio(self) -> float:
        """Normal damping ratio zeta giving exactly ``restitution`` for the clipped law."""
        return damping_ratio_for_restitution(self.restitution)


def effective_modulus(e1: float, nu1: float, e2: float, nu2: float) -> float:
    """Hertz contact modulus E* = ((1 - nu1^2)/E1 + (1 - nu2^2)/E2)^-1 [Pa]."""
    return 1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2)


@njit(cache=True)
def hertz_secant_stiffness(e_star, surface_radius, point_radius, reference_penetration):
    """Linear normal stiffness K_n = 4/3 E* sqrt(R* d_ref) [N/m].

    ``surface_radius`` R1 [m] is the surface's local radius of curvature (``inf`` for a plane,
    giving R* = R2); ``point_radius`` R2 [m]; ``e_star`` [Pa].
    """
    inverse = 1.0 / point_radius
    if surface_radius > 0.0 and math.isfinite(surface_radius):
        inverse += 1.0 / surface_radius
    return 4.0 / 3.0 * e_star * math.sqrt(reference_penetration / inverse)


@njit(cache=True)
def normal_force(depth, depth_rate, stiffness, damping):
    """Normal contact force magnitude N >= 0 [N] (0 when ``depth`` <= 0 or the law would pull).

    ``depth`` [m] positive inside, ``depth_rate`` [m/s] its time derivative (-v . n).
    """
    if depth <= 0.0:
        return 0.0
    force = stiffness * depth + damping * depth_rate
    return force if force > 0.0 else 0.0


@njit(cache=True)
def turn_into_tangent_plane(spring, normal):
    """Remove the normal part of ``spring`` (3,) in place, keeping its length [m].

    The surface normal under a sliding point turns; the stored tangential displacement must
    stay tangent without growing or shrinking.
    """
    length = math.sqrt(spring[0] ** 2 + spring[1] ** 2 + spring[2] ** 2)
    if length == 0.0:
        return
    along = spring[0] * normal[0] + spring[1] * normal[1] + spring[2] * normal[2]
    for k in range(3):
        spring[k] -= along * normal[k]
    remaining = math.sqrt(spring[0] ** 2 + spring[1] ** 2 + spring[2] ** 2)
    scale = length / remaining if remaining > 0.0 else 0.0
    for k in range(3):
        spring[k] *= scale


@njit(cache=True)
def friction_force(spring, tangential_velocity, normal_force_value, stiffness, damping, mu, force, spring_rate):
    """Stick-slip friction (Eq. 15) as a rate law; writes ``force`` (3,) [N] and ``spring_rate`` (3,) [m/s].

    ``spring`` [m] must lie in the tangent plane and ``tangential_velocity`` [m/s] is the
    point's velocity relative to the surface with its normal part removed. The trial force is
    -(K_t s + C_t v_t). Stick (|trial| <= mu N): the force is the trial force and the spring
    follows the slip velocity, ds/dt = v_t. Slip: the force has the Coulomb magnitude mu N along
    the trial force and the spring stops stretching: the part of v_t that would lengthen it is
    removed (perfectly plastic flow), so in steady sliding the force is mu N against v_t. The
    same law serves every integrator: the spring is part of the integrated state. Returns True
    when slipping.
    """
    trial_sq = 0.0
    for k in range(3):
        force[k] = -(stiffness * spring[k] + damping * tangential_velocity[k])
        spring_rate[k] = tangential_velocity[k]
        trial_sq += force[k] ** 2
    limit = mu * normal_force_value
    if trial_sq <= limit * limit:
        return False
    trial = math.sqrt(trial_sq)
    stretch = 0.0  # component of v_t along the stretching direction -trial / |trial|
    for k in range(3):
        force[k] *= limit / trial
        stretch -= tangential_velocity[k] * force[k]
    if stretch > 0.0 and limit > 0.0:
        for k in range(3):
            spring_rate[k] -= stretch / limit * (-force[k] / limit)
    return True


def clipped_restitution(zeta: float) -> float:
    """Restitution of the linear spring-dashpot whose force is clipped at zero.

    Dimensionless (sqrt(k/m) = 1, v0 = 1): x'' + 2 zeta x' + x = 0, x(0) = 0, x'(0) = 1, so
    x(t) = (e^(r1 t) - e^(r2 t)) / (r1 - r2) with r = -zeta +- sqrt(zeta^2 - 1) (complex when
    under-damped). The point leaves when the force x + 2 zeta x' first falls to zero (x' < 0
    then, and the force stays negative on the way out), so e = -x'(t_end). Valid for any
    zeta >= 0, also over-damped (zeta > 1), where e keeps falling towards 0.
    """
    if not (zeta >= 0.0 and math.isfinite(zeta)):
        raise ValueError(f"damping ratio zeta={zeta} must be a finite number >= 0")
    if zeta == 0.0:
        return 1.0
    if abs(zeta - 1.0) < 1e-9:
        zeta = 1.0 + 1e-9  # the double root: step off it, the solution is continuous in zeta
    root = cmath.sqrt(zeta * zeta - 1.0)
    r1, r2 = -zeta + root, -zeta - root

    def velocity(t):
        return ((r1 * cmath.exp(r1 * t) - r2 * cmath.exp(r2 * t)) / (r1 - r2)).real

    def force(t):
        x = ((cmath.exp(r1 * t) - cmath.exp(r2 * t)) / (r1 - r2)).real
        return x + 2.0 * zeta * velocity(t)

    # bracket the first zero of the force (it starts at 2 zeta > 0) by marching
    step = 0.05 / max(1.0, zeta)
    t = step
    while force(t) > 0.0:
        t += step
        if t > 1e6:
            raise RuntimeError(f"no rebound found for zeta={zeta}")
    t_end = brentq(force, t - step, t, xtol=1e-15, rtol=1e-15)
    return -velocity(t_end)


def damping_ratio_for_restitution(restitution: float) -> float:
    """The damping ratio zeta whose clipped spring-dashpot rebounds with ``restitution``."""
    if not 0.0 < restitution <= 1.0:
        raise ValueError(f"restitution={restitution} must be in (0, 1]")
    if restitution == 1.0:
        return 0.0
    high = 1.0
    while clipped_restitution(high) > restitution:
        high *= 2.0
    return brentq(lambda z: clipped_restitution(z) - restitution, 0.0, high, xtol=1e-14)


def paper_damping_ratio(restitution: float) -> float:
    """The paper's Eq. 14 damping ratio -ln(e) / sqrt(pi^2 + ln(e)^2) (unclipped law)."""
    log_e = math.log(restitution)
    return -log_e / math.sqrt(math.pi**2 + log_e**2)


__all__ = [
    "CONTACT_LAWS",
    "ContactParameters",
    "DAMPING_MASSES",
    "clipped_restitution",
    "damping_ratio_for_restitution",
    "effective_modulus",
    "friction_force",
    "hertz_secant_stiffness",
    "normal_force",
    "paper_damping_ratio",
    "turn_into_tangent_plane",
]
