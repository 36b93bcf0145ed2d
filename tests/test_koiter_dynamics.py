"""The Koiter bending in the dynamics: the director condensation, its Kelvin-Voigt damping, and the steppers.

Checks: the director solve's residual; the condensed force against central differences of W*(x) = min_theta W;
the damping force against central differences of the Rayleigh function R (minimised over the directors' rates),
zero for rigid velocities, dissipation >= 0; energy conservation of the undamped free chassis (kick-drift, RK45);
stepper runs with both bending models; the configuration's bad values.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexland_env.config import ConfigError, ProbeConfig
from flexland_env.probe import koiter_kernels as KK
from flexland_env.probe.chassis import disk_mesh
from flexland_env.probe.shell import DiscreteShell


def _chassis_shell(midedge="director", edge=0.25):
    """The chassis' ring mesh (radius 1 m), coarse, silicone, Koiter bending."""
    v, t = disk_mesh(1.0, edge)
    return DiscreteShell(v, t, "silicone_rubber", 0.02, bending="koiter", midedge=midedge)


def _bent(shell, seed=0, amplitude=0.03):
    """A smoothly bent and slightly rough shape of the shell's rest positions."""
    x = shell.rest_positions.copy()
    r2 = (x[:, :2] ** 2).sum(axis=1)
    x[:, 2] += 0.2 * r2 + 0.1 * x[:, 0] * x[:, 1]
    return x + amplitude * 0.1 * np.random.default_rng(seed).standard_normal(x.shape)


def _condensed_energy(shell, x, warm):
    theta, iterations = shell.koiter.condense_directors(x, warm)
    assert iterations >= 0
    return shell.energy(x, theta), theta


@pytest.mark.parametrize("midedge", ["director", "average"])
def test_director_solve_residual_and_condensed_force(midedge):
    shell = _chassis_shell(midedge)
    x = _bent(shell)
    k = shell.koiter
    theta, iterations = k.condense_directors(x)
    if midedge == "director":
        assert 1 <= iterations <= 10
        _, g = shell.generalized_forces(x, theta)
        h = shell.hessian(x, theta).diagonal()[3 * shell.n_vertices:]
        assert np.abs(g / h).max() <= KK.DIRECTOR_TOLERANCE  # the solve's residual, scaled to an angle [rad]
        # it is a minimum: any other directors store more
        assert shell.bending_energy(x, theta + 1e-3 * np.sin(np.arange(len(theta)))) > shell.bending_energy(x, theta)
    else:
        assert iterations == 0 and not theta.any()
    directors = theta if midedge == "director" else None
    force = shell.forces(x, directors)
    rng = np.random.default_rng(1)
    step = 1e-6
    for _ in range(6):
        i, j = int(rng.integers(shell.n_vertices)), int(rng.integers(3))
        xp, xm = x.copy(), x.copy()
        xp[i, j] += step
        xm[i, j] -= step
        wp = _condensed_energy(shell, xp, directors)[0]
        wm = _condensed_energy(shell, xm, directors)[0]
        fd = -(wp - wm) / (2 * step)
        assert abs(force[i, j] - fd) <= 1e-5 * np.abs(force).max() + 1e-9, (i, j, force[i, j], fd)


def _rayleigh(shell, x, v, theta, theta_rate):
    """R = sum_t tau_t dPhi'^T C dPhi' with given director rates, from the kernels' pieces in NumPy."""
    k = shell.koiter
    ka = k.kernel_arrays
    ne = len(k.edges)
    psi, grad = np.empty(ne), np.empty((ne, 4, 3))
    KK.edge_angle_derivatives(x, k.edges, k.edge_kind, k.edge_ghost, psi, grad, grad, False)
    vv = np.zeros((ne, 4, 3))
    interior = k.edge_kind == KK.EDGE_INTERIOR
    vv[:, :3] = v[k.edges[:, :3]]
    vv[interior, 3] = v[k.edges[interior, 3]]
    psi_rate = np.einsum("eak,eak->e", grad, vv)
    beta = k.edge_psi_weight[k.tri_edges] * psi[k.tri_edges] + k.tri_edge_sign * k.edge_director_weight[k.tri_edges] * theta[k.tri_edges]
    slope = 2.0 * (1.0 + np.tan(beta) ** 2)
    assert ka.curvature == 2  # tan
    beta_rate = (k.edge_psi_weight[k.tri_edges] * psi_rate[k.tri_edges]
                 + k.tri_edge_sign * k.edge_director_weight[k.tri_edges] * theta_rate[k.tri_edges])
    r = slope * beta_rate
    return float(np.einsum("t,ti,tij,tj->", shell.tri_loss_time, r, k.tri_bending_form, r))


def _minimum_rate(shell, x, v, theta):
    """The director rates minimising R (R is quadratic in them: a dense solve of its exact normal equations)."""
    ne = len(shell.koiter.edges)
    r0 = _rayleigh(shell, x, v, theta, np.zeros(ne))
    a, b = np.zeros((ne, ne)), np.zeros(ne)
    unit = np.eye(ne)
    single = np.array([_rayleigh(shell, x, v, theta, unit[i]) for i in range(ne)])
    for i in range(ne):
        b[i] = (_rayleigh(shell, x, v, theta, unit[i]) - _rayleigh(shell, x, v, theta, -unit[i])) / 2.0
    for i in range(ne):
        for j in range(i, ne):
            a[i, j] = a[j, i] = _rayleigh(shell, x, v, theta, unit[i] + unit[j]) - single[i] - single[j] + r0 \
                if i != j else 2.0 * (single[i] - r0 - b[i])
    free = np.diag(a) > 0
    rate = np.zeros(ne)
    rate[free] = np.linalg.solve(a[np.ix_(free, free)], -b[free])
    return rate


@pytest.mark.parametrize("midedge", ["director", "average"])
def test_koiter_damping_is_the_gradient_of_the_rayleigh_function(midedge):
    shell = _chassis_shell(midedge, edge=0.4)
    x = _bent(shell)
    theta = shell.koiter.condense_directors(x)[0]
    directors = theta if midedge == "director" else None
    if midedge == "average":
        theta = np.zeros(len(shell.koiter.edges))
    v = np.random.default_rng(2).standard_normal(x.shape) * 0.01
    force = shell.damping_forces(x, v, directors)
    power = shell.dissipated_power(x, v, directors)
    rate = _minimum_rate(shell, x, v, theta) if midedge == "director" else np.zeros(len(theta))
    r = _rayleigh(shell, x, v, theta, rate)
    # membrane part apart: the membrane damping kernel is tested in the shell's own tests
    hinge_free = DiscreteShell(shell.rest_positions, shell.triangles, "silicone_rubber", 0.02)
    f_membrane = np.zeros_like(x)
    from flexland_env.probe import shell_kernels as K
    p_membrane = K.add_membrane_damping_forces(x, v, hinge_free.triangles, hinge_free.tri_stiffness,
                                               hinge_free.tri_loss_time, f_membrane)
    assert power - p_membrane == pytest.approx(2.0 * r, rel=1e-7)
    assert power - p_membrane > 0.0
    assert -np.vdot(force, v) == pytest.approx(power, rel=1e-9)
    step = 1e-6
    rng = np.random.default_rng(3)
    scale = np.abs(force - f_membrane).max()
    for _ in range(6):
        i, j = int(rng.integers(shell.n_vertices)), int(rng.integers(3))
        vp, vm = v.copy(), v.copy()
        vp[i, j] += step
        vm[i, j] -= step
        # envelope: dR*/dv at the minimising rates is dR/dv at fixed rates
        fd = -(_rayleigh(shell, x, vp, theta, rate) - _rayleigh(shell, x, vm, theta, rate)) / (2 * step)
        assert abs(force[i, j] - f_membrane[i, j] - fd) <= 1e-6 * scale, (i, j)


@pytest.mark.parametrize("midedge", ["director", "average"])
def test_koiter_damping_does_not_damp_rigid_motion(midedge):
    shell = _chassis_shell(midedge)
    x = _bent(shell)
    directors = shell.koiter.condense_directors(x)[0] if midedge == "director" else None
    translation = np.tile([0.3, -0.2, 0.5], (shell.n_vertices, 1))
    assert np.abs(shell.damping_forces(x, translation, directors)).max() == 0.0
    omega = np.array([0.2, -0.4, 0.7])
    rotation = np.cross(omega, x - x.mean(axis=0))
    deform = np.random.default_rng(4).standard_normal(x.shape) * 0.5
    scale = np.abs(shell.damping_forces(x, deform, directors)).max()
    assert np.abs(shell.damping_forces(x, rotation, directors)).max() <= 1e-9 * scale


def test_bad_bending_config_values_name_the_field():
    with pytest.raises(ConfigError, match="probe.bending"):
        ProbeConfig(bending="kirchhoff")
    with pytest.raises(ConfigError, match="probe.midedge"):
        ProbeConfig(midedge="mean")
    assert ProbeConfig().bending == "koiter" and ProbeConfig().midedge == "director"


# ------------------------------------------------------------------------------------------- steppers
from flexland_env.config import load_scene  # noqa: E402
from flexland_env.dynamics import Simulator  # noqa: E402
from flexland_env.dynamics.forces import DIRECTOR_FAILURES, DIRECTOR_ITERATIONS, DIRECTOR_SOLVES  # noqa: E402

#: a free, spinless, weightless coarse chassis far from any surface.
FREE = {"probe.edge_length": 0.15, "integrator.fast_flight": False, "asteroid.gravity.model": "uniform",
        "asteroid.gravity.uniform_acceleration": (0.0, 0.0, 0.0), "asteroid.rotation_period": 1e15,
        "initial.position": [0.0, 0.0, 400.0], "initial.velocity": [0.0, 0.0, 0.0],
        "initial.angular_velocity": [0.2, 0.1, 0.3]}


def _bent_free_chassis(bending, midedge="director", method="symplectic_euler", damped=False):
    sim = Simulator(load_scene(None, {**FREE, "probe.bending": bending, "probe.midedge": midedge,
                                      "integrator.method": method}))
    if not damped:
        sim.probe.shell.tri_loss_time[:] = 0.0
        sim.probe.shell.hinge_loss_time[:] = 0.0
    x = sim.state.position
    sim.state.position[:, 2] += 0.01 * (x[:, 0] ** 2 + x[:, 1] ** 2) + 0.005 * x[:, 0] * x[:, 1]
    sim._refresh()
    sim.initial_energy = sim.ledger().mechanical
    return sim


@pytest.mark.parametrize("bending, midedge, method", [("koiter", "director", "symplectic_euler"),
                                                      ("koiter", "average", "symplectic_euler"),
                                                      ("hinge", "director", "symplectic_euler"),
                                                      ("koiter", "director", "rk45"), ("hinge", "director", "rk45")])
def test_the_undamped_free_chassis_keeps_its_energy(bending, midedge, method):
    sim = _bent_free_chassis(bending, midedge, method)
    start = sim.ledger()
    elastic = start.membrane + start.bending
    assert elastic > 1e-3
    sim.integrator.advance(sim.state, 0.01)
    sim._refresh()
    end = sim.ledger()
    assert end.material_dissipation == 0.0
    assert abs(end.balance) < 2e-3 * elastic, (end.balance, elastic)
    assert abs(end.bending - start.bending) > 1e-3 * start.bending, "the chassis must vibrate"
    solves = sim.work.director_solves
    if bending == "koiter" and midedge == "director":
        assert solves[DIRECTOR_SOLVES] > 0 and solves[DIRECTOR_FAILURES] == 0
        assert solves[DIRECTOR_ITERATIONS] <= 3 * solves[DIRECTOR_SOLVES]
        theta = sim.probe.shell.koiter.condense_directors(sim.state.position[:sim.probe.n_vertices])[0]
        assert np.abs(sim.state.directors - theta).max() < 1e-8  # the state carries the solved directors
    else:
        assert not solves.any()


@pytest.mark.parametrize("method", ["symplectic_euler", "implicit"])
def test_the_damped_koiter_chassis_dissipates_and_balances(method):
    sim = _bent_free_chassis("koiter", method=method, damped=True)
    start = sim.ledger()
    sim.integrator.advance(sim.state, 0.01)
    sim._refresh()
    end = sim.ledger()
    assert end.material_dissipation > 0.05 * (start.membrane + start.bending)
    assert abs(end.balance) < 5e-3 * (start.membrane + start.bending), (end.balance, start.membrane + start.bending)
    assert sim.work.director_solves[DIRECTOR_FAILURES] == 0


def test_the_damped_kick_runs_the_koiter_chassis():
    sim = _bent_free_chassis("koiter", damped=True)
    from flexland_env.dynamics.steppers.damped_kick import DampedKick
    start = sim.ledger()
    stepper = DampedKick(sim.model, sim.work, 1e-3, 1e-12)
    stepper.advance(sim.state, 0.01)
    sim._refresh()
    end = sim.ledger()
    assert end.material_dissipation > 0.05 * (start.membrane + start.bending)
    assert abs(end.balance - sim.state.scheme_dissipation) < 0.1 * (start.membrane + start.bending)
    assert stepper.newton_iterations > 0
