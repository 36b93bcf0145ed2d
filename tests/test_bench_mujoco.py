"""The MuJoCo peer benchmark (flexland_env.bench.mujoco_peer): the MuJoCo model is the probe it claims to be,
its stable-step search finds a real boundary, and the benchmark names the extra when MuJoCo is missing."""

import math
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flexland_env.bench import mujoco_peer
from flexland_env.cli import main
from flexland_env.config import load_scene
from flexland_env.dynamics import Simulator
from flexland_env.bench.mujoco_peer import PEER, first_rebound, restitution_damping_ratio
from flexland_env.probe.chassis import BLOCK_OFFSET, BLOCKS_MASS, CHASSIS_MASS, make_chassis

EDGE = 0.3  # 55 vertices: every check below runs in well under a second
ZETA = restitution_damping_ratio(0.3)


def test_missing_mujoco_names_the_extra(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    with pytest.raises(ImportError, match=r"flexland-env\[bench\]"):
        mujoco_peer.require_mujoco()
    assert main(["bench", "mujoco", "--edges", "0.3"]) == 2  # before any simulation
    assert "pip install 'flexland-env[bench]'" in capsys.readouterr().err


def test_bad_option_is_named(capsys):
    assert main(["bench", "mujoco", "--edges", "0.3", "0.7"]) == 2
    assert "--edges 0.7 is outside the allowed range [0.02, 0.5] m" in capsys.readouterr().err


@pytest.mark.parametrize("restitution", [0.1, 0.3, 0.8])
def test_damping_ratio_gives_the_restitution(restitution):
    """A unit spring-dashpot x'' + 2 zeta x' + x = 0 hit at unit speed leaves at ``restitution`` (integrated)."""
    zeta = restitution_damping_ratio(restitution)
    leaves = lambda t, y: y[0]  # noqa: E731 (back at the surface)
    leaves.terminal, leaves.direction = True, 1.0
    out = solve_ivp(lambda t, y: [y[1], -2.0 * zeta * y[1] - y[0]], (0.0, 10.0), [0.0, -1.0], events=leaves,
                    rtol=1e-10, atol=1e-12, first_step=1e-6)
    assert out.t_events[0].size == 1
    assert out.y_events[0][0][1] == pytest.approx(restitution, rel=1e-6)


def test_first_rebound_is_the_energy_when_the_first_spell_ends():
    events = [(1, 0.5, None, 15.0), (0, 0.52, None, 3.0), (1, 0.53, None, 2.9), (0, 0.7, None, 2.0),
              (1, 1.9, None, 1.0)]
    assert first_rebound(events) == 2.0  # the touch at 0.53 s is within SPELL_GAP: the same spell
    assert first_rebound(events[:3]) is None  # still in contact


@pytest.fixture(scope="module")
def peer():
    pytest.importorskip("mujoco")
    return mujoco_peer.mujoco_peer(EDGE, 1e-4, 0.0, 0.02, ZETA)


def test_model_is_the_probe(peer):
    import mujoco

    model, data, chassis = peer.model, peer.data, peer.chassis
    assert math.fsum(model.body_mass) == pytest.approx(CHASSIS_MASS + BLOCKS_MASS, rel=1e-14)
    flexland = make_chassis(EDGE)
    assert model.nflexvert == len(flexland.vertices)
    np.testing.assert_allclose(data.flexvert_xpos, flexland.vertices + [0.0, 0.0, PEER.height], atol=1e-12)
    cylinders = [g for g in range(model.ngeom) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER]
    assert len(cylinders) == 3
    centres = data.geom_xpos[cylinders] - [0.0, 0.0, PEER.height]
    np.testing.assert_allclose(np.hypot(centres[:, 0], centres[:, 1]), BLOCK_OFFSET, atol=1e-12)
    azimuths = np.sort(np.degrees(np.arctan2(centres[:, 1], centres[:, 0])) % 360.0)
    np.testing.assert_allclose(azimuths, [0.0, 120.0, 240.0], atol=1e-9)
    np.testing.assert_allclose(model.geom_size[cylinders, 0], chassis.block_radius)
    # the release: every body moves at the scene's velocity, the kinetic energy is M v^2 / 2
    assert peer.initial_kinetic == pytest.approx(0.5 * (CHASSIS_MASS + BLOCKS_MASS) * np.dot(PEER.velocity,
                                                                                             PEER.velocity))


def test_bending_reactions_reach_the_blocks(peer):
    """In free flight without gravity the chassis, bent by random vertex velocities, keeps its linear momentum:
    the shell forces on the footprint vertices act on the block bodies (the blocks are attached)."""
    import mujoco

    model, data = peer.model, peer.data
    gravity = model.opt.gravity.copy()
    model.opt.gravity[:] = 0.0
    try:
        peer.reset()
        data.qpos[[model.jnt_qposadr[j] + 2 for j in range(model.njnt)
                   if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]] += 1.0  # clear of the plane
        rng = np.random.default_rng(1)
        slides = [model.jnt_dofadr[j] for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE]
        data.qvel[slides] += 0.05 * rng.standard_normal(len(slides))
        data.qpos[[model.jnt_qposadr[j] for j in range(model.njnt) if model.jnt_type[j] ==
                   mujoco.mjtJoint.mjJNT_SLIDE and model.jnt_axis[j][2] == 1.0]] += 1.0
        mujoco.mj_forward(model, data)
        mujoco.mj_subtreeVel(model, data)
        before = data.subtree_linvel[0].copy()
        mujoco.mj_step(model, data, nstep=2000)
        mujoco.mj_forward(model, data)
        assert data.ncon == 0
        assert np.abs(data.qfrc_spring).max() > 1.0  # the shell is loaded
        mujoco.mj_subtreeVel(model, data)
        np.testing.assert_allclose(data.subtree_linvel[0], before, atol=1e-8)
    finally:
        model.opt.gravity[:] = gravity
        peer.reset()


def test_stable_step_is_a_boundary():
    pytest.importorskip("mujoco")
    found = mujoco_peer.stable_step(EDGE, 0.0, 0.02, ZETA, tolerance=0.05)
    dt = found["dt"]
    assert found["unstable_dt"] is not None and found["unstable_dt"] <= 1.05 * dt * (1 + 1e-12)
    stable = mujoco_peer.mujoco_peer(EDGE, dt, 0.0, 0.02, ZETA)
    assert mujoco_peer.mujoco_stable(stable) == (True, "")
    assert np.isfinite(stable.data.qpos).all()
    assert PEER.duration <= stable.data.time < PEER.duration + dt  # the whole run
    ok, why = mujoco_peer.mujoco_stable(mujoco_peer.mujoco_peer(EDGE, 2.0 * dt, 0.0, 0.02, ZETA))
    assert not ok and why


@pytest.mark.parametrize("loss_time", [0.0, mujoco_peer.SILICONE.loss_time])
def test_measured_boundary_is_flexlands_shell_estimate(loss_time):
    """MuJoCo's measured largest stable step on the peer scene is flexland's own stability estimate of the same
    shell (its fastest mode, with the Kelvin-Voigt damping's limit on it): the two discretisations agree on the
    chassis' highest frequency and on the damping's effect."""
    pytest.importorskip("mujoco")
    found = mujoco_peer.stable_step(EDGE, loss_time, 0.02, ZETA, tolerance=0.02)
    scene = load_scene(None, {**mujoco_peer.flexland_overrides(EDGE), "probe.loss_time": loss_time})
    estimate = Simulator(scene).stability["shell"]
    assert 0.97 * found["dt"] <= estimate <= 1.03 * found["unstable_dt"]
