"""Rerun recordings: read back with rerun-sdk's own reader, entities, frame counts, poses, robustness."""

import json
import math

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("rerun", reason="rerun recordings need the viz extra: pip install -e .[viz]")

import flexland_env  # noqa: E402,F401  (registers FlexProbeLanding-v0)
from flexland_env.config import InitialConfig  # noqa: E402
from flexland_env.dynamics import SimulationError, Simulator  # noqa: E402
from flexland_env.recording import Recording, RerunRecorder, run_recorded, summarise  # noqa: E402
from flexland_env.recording.geometry import LEDGER_TERMS  # noqa: E402
from flexland_env.recording.readback import values  # noqa: E402
from flexland_env.recording.stream import ARROW_PER_NEWTON  # noqa: E402

FRAME_ENTITIES = ("probe/chassis", "probe/blocks", "probe/centre_of_mass", "probe/trajectory", "probe/contacts",
                  "probe/jets", "scalars/energy", "scalars/height", "scalars/drift", "scalars/speed")
#: a cheap env: the whole probe one rigid body, one chassis material, 5 s episodes (10 steps).
CHEAP_ENV = {"scene.probe.model": "rigid", "time_limit": 5.0, "reset.materials": ["silicone_rubber"]}


@pytest.fixture(scope="module")
def simulator():
    sim = Simulator()
    return sim, sim.scene.initial


@pytest.fixture
def sim(simulator):
    """The default scene's simulator, back at its start (``reset_state`` also replaces ``scene.initial``)."""
    sim, initial = simulator
    sim.reset_state(initial)
    return sim


def test_a_landing_recording_holds_every_entity_and_one_frame_per_sample(sim, tmp_path):
    path = tmp_path / "landing.rrd"
    with Recording(path, sim) as rec:
        run_recorded(sim, rec, until=0.5)
    summary = summarise(path)
    for static in ("/asteroid/shape", "/landing/site/surface", "/landing/site/point"):
        assert summary[static]["static"] and summary[static]["frames"] == 0, static
    expected = np.arange(6) * 0.1  # the start and every 0.1 s sample
    for name in FRAME_ENTITIES:
        entry = summary[f"/landing/{name}"]
        assert entry["frames"] == 6, name
        np.testing.assert_allclose(entry["times"], expected, atol=1e-9, err_msg=name)
    assert rec.frames == {"landing": 6}
    from rerun.chunk import RrdReader

    assert len(RrdReader(str(path)).blueprints()) == 1  # the viewer layout

    # the last frame is the simulator's state, body frame
    s = sim.state
    chassis = values(path, "/landing/probe/chassis", "Mesh3D:vertex_positions")[-1]
    np.testing.assert_array_equal(chassis, (s.origin + s.position[:sim.probe.n_vertices]).astype(np.float32))
    com = values(path, "/landing/probe/centre_of_mass", "Points3D:positions")[-1]
    np.testing.assert_allclose(com[0], sim.centre_of_mass()[0], rtol=1e-7)
    energy = values(path, "/landing/scalars/energy", "Scalars:scalars")[-1]
    ledger = sim.ledger().as_dict()
    np.testing.assert_array_equal(energy, [ledger[t] for t in LEDGER_TERMS])
    strip = values(path, "/landing/probe/trajectory", "LineStrips3D:strips")[-1]
    assert np.asarray(strip).reshape(-1, 3).shape == (6, 3)


def test_recording_does_not_change_the_run(sim, tmp_path):
    initial = sim.scene.initial
    with Recording(tmp_path / "a.rrd", sim) as rec:
        run_recorded(sim, rec, until=0.3)
    recorded = sim.state.copy()
    sim.reset_state(initial)
    sim.run(until=0.3)
    for name in ("origin", "position", "velocity", "block_centre", "block_velocity", "block_attitude"):
        np.testing.assert_array_equal(getattr(sim.state, name), getattr(recorded, name), err_msg=name)


def test_blocks_follow_a_turned_probe(sim, tmp_path):
    # the probe rotated by 40 deg about (1, 1, 0)/sqrt(2): every block's cylinder turns with it
    angle, axis = math.radians(40.0), np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0)
    q = (math.cos(angle / 2), *(math.sin(angle / 2) * axis))
    sim.reset_state(InitialConfig(position=(0.0, 0.0, 260.0), velocity=(0.0, 0.0, 0.0), attitude=q,
                                  angular_velocity=(0.0, 0.0, 0.0)))
    path = tmp_path / "turned.rrd"
    with Recording(path, sim) as rec:
        rec.frame()
    quaternions = values(path, "/landing/probe/blocks", "Cylinders3D:quaternions")[0]
    expected = np.array([q[1], q[2], q[3], q[0]])  # rerun stores x, y, z, w
    for got in quaternions:
        assert min(np.abs(got - expected).max(), np.abs(got + expected).max()) < 1e-6
    # the cylinder centres are the blocks' own mass points (indices nv.., at the cylinder centre of mass)
    centres = values(path, "/landing/probe/blocks", "Cylinders3D:centers")[0]
    nv = sim.probe.n_vertices
    np.testing.assert_allclose(centres, sim.state.origin + sim.state.position[nv:nv + 3], atol=1e-4)


def test_a_run_that_raises_midway_leaves_a_readable_file(sim, tmp_path, monkeypatch):
    calls = {"n": 0}
    advance = sim.advance

    def failing(until):
        calls["n"] += 1
        if calls["n"] == 4:
            raise SimulationError(sim.state.time, "injected failure")
        advance(until)

    monkeypatch.setattr(sim, "advance", failing)
    path = tmp_path / "failed.rrd"
    with pytest.raises(SimulationError, match="injected failure"):
        with Recording(path, sim) as rec:
            run_recorded(sim, rec, until=1.0)
    summary = summarise(path)
    assert summary["/landing/probe/chassis"]["frames"] == 4  # the start and the three samples before the error
    np.testing.assert_allclose(summary["/landing/probe/chassis"]["times"], [0.0, 0.1, 0.2, 0.3], atol=1e-9)
    texts = values(path, "/landing/events", "TextLog:text")
    assert any("injected failure" in str(t) for t in texts)


def test_the_env_wrapper_records_every_step_of_every_episode(tmp_path):
    path = tmp_path / "rollouts.rrd"
    env = RerunRecorder(gym.make("FlexProbeLanding-v0", overrides=CHEAP_ENV), path)
    push = np.zeros(9, dtype=np.float32)
    push[2] = -1.0  # block 0 pressed towards the surface
    steps, rewards, heights = [], [], []
    for seed in (0, 1):
        _, info = env.reset(seed=seed)
        n, total, height = 0, [], [info["height"]]
        while True:
            _, reward, terminated, truncated, info = env.step(push)
            n += 1
            total.append(reward)
            height.append(info["height"])
            if terminated or truncated:
                break
        steps.append(n)
        rewards.append(total)
        heights.append(height)
    base = env.unwrapped
    jets = (np.clip(push, -1, 1).reshape(3, 3) * base.config.thrusters.max_thrust) @ base.frame  # site -> body
    env.close()
    summary = summarise(path)
    for k, n in enumerate(steps):
        for name in FRAME_ENTITIES:
            assert summary[f"/episode_{k}/{name}"]["frames"] == n + 1, (k, name)
        assert summary[f"/episode_{k}/scalars/reward/total"]["frames"] == n
        got = [float(v[0]) for v in values(path, f"/episode_{k}/scalars/reward/total", "Scalars:scalars")]
        np.testing.assert_allclose(got, rewards[k], rtol=1e-12)
        recorded = [float(v[0]) for v in values(path, f"/episode_{k}/scalars/height", "Scalars:scalars")]
        np.testing.assert_allclose(recorded, heights[k], atol=1e-6)  # the env's own reading, every step
        for term in ("settle", "failure", "drift", "speed", "propellant"):
            assert f"/episode_{k}/scalars/reward/{term}" in summary
    arrows = values(path, "/episode_1/probe/jets", "Arrows3D:vectors")[-1]
    np.testing.assert_allclose(arrows, ARROW_PER_NEWTON * jets[:1], rtol=1e-6)
    assert np.linalg.norm(jets[0]) > 0.9  # the push was on


def test_the_env_wrapper_keeps_the_frames_before_an_error(tmp_path, monkeypatch):
    path = tmp_path / "broken.rrd"
    env = RerunRecorder(gym.make("FlexProbeLanding-v0", overrides=CHEAP_ENV), path)
    env.reset(seed=0)
    zero = np.zeros(9, dtype=np.float32)
    env.step(zero)
    env.step(zero)
    monkeypatch.setattr(env.env, "step", lambda action: (_ for _ in ()).throw(RuntimeError("boom")))
    with pytest.raises(RuntimeError, match="boom"):
        env.step(zero)
    with pytest.warns(Warning, match="no footer"):  # the file was never closed: no footer yet
        summary = summarise(path)
        texts = values(path, "/episode_0/events", "TextLog:text")
    assert summary["/episode_0/probe/chassis"]["frames"] == 3
    assert any("boom" in str(t) for t in texts)
    env.close()


def test_bad_input_is_named(sim, tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        Recording(tmp_path / "missing" / "x.rrd", sim)
    with Recording(tmp_path / "x.rrd", sim) as rec:
        with pytest.raises(ValueError, match="reward/x"):
            rec.frame(scalars={"reward/x": float("nan")})
        with pytest.raises(ValueError, match="jets"):
            rec.frame(jets=np.zeros((2, 3)))
        with pytest.raises(ValueError, match="run='landing'"):
            rec.start_run(sim, "landing")
        with pytest.raises(ValueError, match="every"):
            run_recorded(sim, rec, until=0.1, every=0.0)


def test_land_command_writes_a_recording(tmp_path):
    from flexland_env.cli import main

    path = tmp_path / "land.rrd"
    assert main(["land", "--until", "0.3", "--rerun", str(path), "--no-progress", "--json"]) == 0
    assert summarise(path)["/landing/probe/chassis"]["frames"] == 4


def test_passive_baseline_records_its_episodes_and_the_paper_case(tmp_path):
    from agents import passive

    config = tmp_path / "cheap_env.yaml"
    config.write_text("scene: {probe: {model: rigid}}\ntime_limit: 5.0\nreset: {materials: [silicone_rubber]}\n")
    path = tmp_path / "passive.rrd"
    assert passive.main(["--episodes", "1", "--config", str(config), "--rerun", str(path),
                         "--json", str(tmp_path / "passive.json")]) == 0
    result = json.loads((tmp_path / "passive.json").read_text())
    summary = summarise(path)
    for run, steps in (("episode_0", result["episodes"][0]["steps"]), ("paper_case_0", result["paper_case"]["steps"])):
        assert summary[f"/{run}/probe/chassis"]["frames"] == steps + 1, run


def test_the_trajectory_strip_is_thinned_but_keeps_its_ends(sim, tmp_path):
    path = tmp_path / "thin.rrd"
    coms = []
    with Recording(path, sim, trajectory_points=2) as rec:
        for k in range(6):
            if k:
                sim.run(0.1 * k)
            coms.append(sim.centre_of_mass()[0])
            rec.frame()
    strips = [np.asarray(s).reshape(-1, 3) for s in values(path, "/landing/probe/trajectory", "LineStrips3D:strips")]
    # frames kept at a stride doubled whenever more than 2 x stride were logged, plus the last frame
    assert [len(s) for s in strips] == [1, 2, 2, 3, 2, 3]
    np.testing.assert_allclose(strips[-1], np.array(coms)[[0, 4, 5]], rtol=1e-7)
