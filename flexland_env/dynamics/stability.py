"""The stable explicit time step of a probe model, from its own arrays.

An explicit kick-drift step is stable while dt < 2 / omega for the model's highest angular
frequency omega; a Kelvin-Voigt damper of damping ratio zeta lowers the limit to
dt < 2 (sqrt(1 + zeta^2) - zeta) / omega (the stability bound of the damped oscillator under
the same scheme). Three sources are checked:

* the shell: the largest eigenvalue omega^2 of M^-1 K (K the rest Hessian of membrane +
  bending on the free vertices, the Koiter directors condensed out, M the lumped masses) and the largest eigenvalue c of M^-1 C
  (C the Kelvin-Voigt damping matrix, by power iteration on the damping kernels), combined as
  a mode with both: zeta omega = c / 2 (for one material C = tau K and this is omega tau / 2;
  with steel and rubber regions each keeps its own loss time);
* contact: the stiffest contact spring on the lightest contact mass, omega^2 = K_n / m, with
  the contact damping ratio, whose dashpot sees kick-drift's velocities led by half a step
  (:func:`led_damped_limit`);
* both at once: the contact stiffness adds to the shell's on a point.

``free`` is the limit of the steps clear of the surface with the damping by backward Euler
(:func:`damped_kick_limit`, :mod:`flexland_env.dynamics.steppers.damped_kick`): the shell's mode alone, widened
by its damping; it is not part of ``limit``.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import LinearOperator, eigsh

from ..contact import ContactParameters, hertz_secant_stiffness
from ..probe.model import ProbeModel


def damped_limit(omega: float, zeta: float) -> float:
    """Stable step [s] of kick-drift for an oscillator of ``omega`` [rad/s], damping ratio ``zeta``."""
    return 2.0 * (math.sqrt(1.0 + zeta * zeta) - zeta) / omega


def led_damped_limit(omega: float, zeta: float) -> float:
    """Stable step [s] of kick-drift for an oscillator of ``omega`` [rad/s], damping ratio ``zeta``, when the
    damper sees the velocity led by half a step, (3 v_(n-1/2) - v_(n-3/2)) / 2 (the contact law's, in
    :func:`flexland_env.dynamics.steppers.kick_drift.symplectic_euler_steps`).

    With a = omega dt and b = zeta a, the step's characteristic polynomial is
    l^3 + (a^2 + 3 b - 2) l^2 + (1 - 4 b) l + b; a root leaves the unit circle through -1 first, at
    a^2 + 8 b = 4: the limit of :func:`damped_limit` with twice the damping ratio.
    """
    return damped_limit(omega, 2.0 * zeta)


def damped_kick_limit(omega: float, zeta: float) -> float:
    """Stable step [s] for an oscillator of ``omega`` [rad/s], damping ratio ``zeta``, when the damping is
    taken by backward Euler within the kick (:mod:`flexland_env.dynamics.steppers.damped_kick`)."""
    return 2.0 * (math.sqrt(1.0 + zeta * zeta) + zeta) / omega


def damped_kick_amplification(omega_h: float, zeta: float, theta: float = 1.0) -> np.ndarray:
    """The damped kick's map of ``(omega x, v)`` over one step of ``h`` for ``x'' = -omega^2 x - 2 zeta omega x'``
    (``omega_h`` = omega h): the kick takes the elastic force and ``1 - theta`` of the damping at the step's start,
    the stage ``theta`` of it by backward Euler, the drift the stage's velocity,
    ``u = (v - omega h (omega x) - (1 - theta) b v) / (1 + theta b)``, ``b = 2 zeta omega h`` (``theta`` 1: the
    damped kick clear of the surface; 1/2: in contact, :class:`~flexland_env.dynamics.steppers.damped_kick.ContactDampedKick`)."""
    b = 2.0 * zeta * omega_h
    a = 1.0 / (1.0 + theta * b)
    keep = (1.0 - (1.0 - theta) * b) * a
    return np.array([[1.0 - omega_h ** 2 * a, omega_h * keep], [-omega_h * a, keep]])


def damped_kick_scheme_dissipation(start: np.ndarray, omega_h: float, zeta: float, n_steps: int,
                                   theta: float = 1.0) -> float:
    """The numerical dissipation of ``n_steps`` damped kicks of one mode from ``start`` = ``(omega x, v)``
    (mass-normalised, :func:`damped_kick_amplification`'s map): per step the stage's kinetic-energy loss beyond its
    damping work, ``|u* - u|^2 / 2`` (``u*`` after the kick, ``u`` after the stage), what the ledger counts as
    ``scheme_dissipation``."""
    state, b, numerical = np.array(start, dtype=float), 2.0 * zeta * omega_h, 0.0
    for _ in range(n_steps):
        kicked = state[1] - omega_h * state[0] - (1.0 - theta) * b * state[1]
        damped = kicked / (1.0 + theta * b)
        numerical += 0.5 * (kicked - damped) ** 2
        state = np.array([state[0] + omega_h * damped, damped])
    return numerical


def shell_max_eigenvalue(probe: ProbeModel) -> float:
    """Largest eigenvalue of M^-1 K over the free vertices [1/s^2] (bound vertices clamped); K the rest Hessian of
    the energy the points see (the Koiter directors condensed out: :meth:`DiscreteShell.condensed_hessian`)."""
    shell = probe.shell
    nv = probe.n_vertices
    free = np.flatnonzero(probe.point_block[:nv] < 0)
    dofs = (3 * free[:, None] + np.arange(3)).ravel()
    if shell.n_directors:
        hessian = shell.condensed_hessian(shell.rest_positions)
        scale = 1.0 / np.sqrt(np.repeat(probe.point_mass[free], 3))
        full = np.zeros(3 * nv)

        def product(v):
            full[dofs] = scale * v
            return scale * (hessian @ full)[dofs]

        a = LinearOperator((len(dofs), len(dofs)), matvec=product, dtype=float)
    else:
        k = shell.position_hessian(shell.rest_positions)[dofs][:, dofs]
        scale = sp.diags(1.0 / np.sqrt(np.repeat(probe.point_mass[free], 3)))
        a = (scale @ k @ scale).tocsc()
    start = np.ones(a.shape[0])  # a fixed start vector: the same step, bit for bit, in every process
    return float(eigsh(a, k=1, which="LA", return_eigenvectors=False, tol=1e-6, v0=start)[0])


def damping_max_rate(probe: ProbeModel, iterations: int = 200, seed: int = 0) -> float:
    """Largest eigenvalue of M^-1 C [1/s] on the free vertices: power iteration with the damping kernels.

    C v is minus the Kelvin-Voigt damping force of the rest shell moving with velocities v (C is
    symmetric positive semi-definite, so the iteration on M^-1/2 C M^-1/2 converges to the top).
    """
    shell = probe.shell
    nv = probe.n_vertices
    free = probe.point_block[:nv] < 0
    inv_sqrt_m = np.where(free, 1.0 / np.sqrt(probe.point_mass[:nv]), 0.0)[:, None]
    x = shell.rest_positions
    u = np.random.default_rng(seed).standard_normal((nv, 3)) * (inv_sqrt_m > 0)
    rate = 0.0
    for _ in range(iterations):
        norm = np.linalg.norm(u)
        if norm == 0.0:  # no damping at all (loss times zero)
            return 0.0
        u /= norm
        w = -shell.damping_forces(x, u * inv_sqrt_m) * inv_sqrt_m
        rate = float(np.vdot(u, w))
        u = w
    return rate


def plane_contact_stiffness(probe: ProbeModel, contact: ContactParameters, is_contact: np.ndarray) -> np.ndarray:
    """The normal contact springs K_n [N/m] on a plane (the stiffest surface) of the points ``is_contact`` (a
    mask): the Hertz secant stiffness weighted by each point's ``contact_weight`` (the contact law's)."""
    hertz = np.array([hertz_secant_stiffness(e, math.inf, contact.point_radius, contact.reference_penetration)
                      for e in probe.e_star[is_contact]])
    return hertz * probe.contact_weight[is_contact]


def contact_max_frequency(probe: ProbeModel, contact: ContactParameters) -> float:
    """sqrt(K_n / m) [rad/s] of the stiffest contact spring on the lightest contact mass (a plane: the stiffest)."""
    is_contact = probe.contact_offset >= 0
    k_contact = plane_contact_stiffness(probe, contact, is_contact)
    return math.sqrt(float(np.max(k_contact / probe.contact_mass[is_contact])))


def stable_time_step(probe: ProbeModel, contact: ContactParameters) -> dict:
    """The explicit stability limits [s] of ``probe``: per source and overall (``"limit"``)."""
    lam = shell_max_eigenvalue(probe)
    omega_shell = math.sqrt(lam)
    zeta_shell = 0.5 * damping_max_rate(probe) / omega_shell
    omega_contact = contact_max_frequency(probe, contact)
    omega_contact_sq = omega_contact * omega_contact
    limits = {
        "shell": damped_limit(omega_shell, zeta_shell),
        "contact": led_damped_limit(omega_contact, contact.damping_ratio),
        "combined": damped_limit(math.sqrt(lam + omega_contact_sq), 0.0),
    }
    limits["limit"] = min(limits.values())
    limits.update(free=damped_kick_limit(omega_shell, zeta_shell), omega_shell=omega_shell, zeta_shell=zeta_shell,
                  omega_contact=omega_contact)
    return limits


def rigid_time_step(probe: ProbeModel, contact: ContactParameters, subset: np.ndarray | None = None) -> dict:
    """The explicit limit [s] of the rigid rung: every contact spring acting on the whole probe at once.

    ``subset``: indices of the points that make contact (default: every contact point).

    Translation: omega_t^2 = sum K_i / M; rotation: omega_r^2 = sum K_i |r_i|^2 / I_min (r_i from
    the centre of mass); damping: the contact dampers together, zeta = sum C_i / (2 M omega_t), which see the
    velocities led by half a step (:func:`led_damped_limit`, :func:`flexland_env.dynamics.steppers.rigid.rigid_step`).
    All contact points pressed at once is the stiffest case, so this bounds every landing.
    """
    is_contact = probe.contact_offset >= 0
    if subset is not None:
        is_contact &= np.isin(np.arange(probe.n_points), subset)
    stiffness = plane_contact_stiffness(probe, contact, is_contact)
    damping = 2.0 * contact.damping_ratio * np.sqrt(stiffness * probe.contact_mass[is_contact])
    mass = probe.total_mass
    rest = probe.rest_position
    centre = (probe.point_mass[:, None] * rest).sum(axis=0) / mass
    arms = rest - centre
    inertia = (probe.point_mass * (arms * arms).sum(axis=1)).sum() * np.eye(3) - np.einsum(
        "i,ij,ik->jk", probe.point_mass, arms, arms)
    for b in range(probe.n_blocks):
        inertia += np.diag(probe.block_inertia[b])  # upper bound: the blocks' own inertia, any orientation
    omega_t = math.sqrt(stiffness.sum() / mass)
    omega_r = math.sqrt((stiffness * (arms[is_contact] ** 2).sum(axis=1)).sum() / np.linalg.eigvalsh(inertia)[0])
    zeta = damping.sum() / (2.0 * mass * omega_t)
    limit = led_damped_limit(max(omega_t, omega_r), zeta)
    return {"limit": limit, "omega_translation": omega_t, "omega_rotation": omega_r, "zeta_contact": zeta}


def implicit_time_step(probe: ProbeModel, contact: ContactParameters) -> dict:
    """The limit [s] of the implicit scheme (:mod:`flexland_env.dynamics.steppers.implicit`): its shell step is
    unconditionally stable, its contact is explicit, so the kick-drift limit of the stiffest contact
    spring on the lightest contact mass (with the contact damping) bounds the step in contact."""
    omega_contact = contact_max_frequency(probe, contact)
    limit = damped_limit(omega_contact, contact.damping_ratio)
    return {"limit": limit, "contact": limit, "omega_contact": omega_contact}


def shell_modes(probe: ProbeModel) -> tuple[np.ndarray, np.ndarray]:
    """Free-vibration modes of the rest shell on its free vertices (bound vertices clamped), dense.

    Returns ``(omega, shapes)``: angular frequencies [rad/s] ascending (the rigid-body modes
    near zero first) and mode shapes (n_modes, n_vertices, 3) [m], mass-normalised
    (``shape^T M shape = 1`` kg^1/2 units), zero on bound vertices. For small meshes (a dense
    eigenproblem of 3 n_free unknowns).
    """
    shell = probe.shell
    nv = probe.n_vertices
    free = np.flatnonzero(probe.point_block[:nv] < 0)
    dofs = (3 * free[:, None] + np.arange(3)).ravel()
    k = shell.condensed_hessian(shell.rest_positions, dense=True)[np.ix_(dofs, dofs)]
    inv_sqrt_m = 1.0 / np.sqrt(np.repeat(probe.point_mass[free], 3))
    lam, vec = np.linalg.eigh(inv_sqrt_m[:, None] * k * inv_sqrt_m[None, :])
    shapes = np.zeros((len(lam), nv, 3))
    shapes[:, free, :] = (inv_sqrt_m[:, None] * vec).T.reshape(len(lam), len(free), 3)
    return np.sqrt(np.clip(lam, 0.0, None)), shapes


def fixed_step(integrator, stability: dict, what: str, field: str = "dt") -> float:
    """A scene's fixed step [s]: ``integrator.<field>`` (an :class:`flexland_env.config.IntegratorConfig`), or
    ``safety`` times ``stability["limit"]`` when unset; above the limit refused (``ValueError`` naming ``what``)
    unless ``integrator.unsafe``."""
    step = getattr(integrator, field)
    dt = step if step is not None else integrator.safety * stability["limit"]
    if dt > stability["limit"] and not integrator.unsafe:
        raise ValueError(f"integrator.{field}={dt:.3g} s is above {what}: {stability['limit']:.3g} s; "
                         "set integrator.unsafe: true to run it anyway")
    return dt
