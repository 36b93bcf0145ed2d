"""FlexProbeLanding-v0: spaces, observations, reward terms, determinism, bad input, check_env, render.

A coarse, short configuration: the default chassis a few centimetres above the tangent plane of
the site under the site's uniform gravity, 3 s episodes.
"""

import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import flexland_env  # noqa: F401  (registers FlexProbeLanding-v0)
from flexland_env.config import ConfigError, InitialConfig
from flexland_env.envs import OBSERVATION_NAMES, EnvConfig, FlexProbeLanding, load_env_config
from flexland_env.envs.backends import READINGS, read_simulator
from flexland_env.envs.reward import TERMS

SHORT = {
    "scene.asteroid.surface.model": "plane", "scene.asteroid.gravity.model": "uniform",
    "reset.site_angle": 0.0, "reset.height": [0.05, 0.1], "reset.tilt": 0.0, "reset.descent_speed": [0.05, 0.1],
    "reset.materials": ["silicone_rubber"], "time_limit": 3.0,
}


@pytest.fixture(scope="module")
def env():
    return FlexProbeLanding(overrides=SHORT)


def rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append(obs)
        if terminated or truncated:
            break
    return np.stack(out)


def test_spaces_and_first_observation(env):
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (9,), np.float32)
    assert env.observation_space.shape == (len(OBSERVATION_NAMES),) == (17,)
    assert env.observation_space.dtype == np.float32
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    assert info["outcome"] is None and obs[15] == 1.0 and obs[16] == 1.0  # full tank, all the time left
    assert 0.0 < obs[12] < 0.2 and obs[8] > 0.98  # near the plane, upright


def test_observations_are_finite_and_reward_terms_sum_to_the_reward(env):
    env.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(6):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 9).astype(np.float32))
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
        assert set(info["reward_terms"]) == set(TERMS)
        assert reward == pytest.approx(sum(info["reward_terms"].values()), abs=1e-12)
        if terminated or truncated:
            break
    assert info["contact_fraction"] > 0 or info["landing"]["first_contact_time"] is not None


def test_same_seed_same_trajectory_bit_for_bit_after_other_episodes(env):
    actions = np.random.default_rng(5).uniform(-1, 1, (4, 9)).astype(np.float32)
    first = rollout(env, 3, actions)
    rollout(env, 8, actions[::-1])  # something else in between, on the same simulator
    again = rollout(env, 3, actions)
    assert first.tobytes() == again.tobytes()
    other = rollout(env, 4, actions)
    assert not np.array_equal(first[0], other[0]), "another seed must draw another start"


def test_actions_are_clipped_and_the_impulse_budget_runs_out():
    env = FlexProbeLanding(overrides={**SHORT, "thrusters.total_impulse": 6.0})
    env.reset(seed=2)
    clipped = env.step(np.full(9, 5.0, np.float32))
    env.reset(seed=2)
    full = env.step(np.ones(9, np.float32))
    assert clipped[0].tobytes() == full[0].tobytes()
    assert full[4]["impulse_spent"] == pytest.approx(9 * 1.0 * 0.5)  # nine 1 N thrusters for 0.5 s
    _, _, _, _, info = env.step(np.ones(9, np.float32))
    assert info["impulse_spent"] == pytest.approx(1.5) and info["propellant_left"] == 0.0
    obs, _, _, _, info = env.step(np.ones(9, np.float32))
    assert info["impulse_spent"] == 0.0 and obs[15] == 0.0


def test_any_real_dtype_of_action_is_taken_as_its_value(env):
    steps = {}
    for dtype in (np.float32, np.float64, np.float16, np.int64, np.bool_, np.dtype(">f4")):
        env.reset(seed=4)
        obs, reward, *_ = env.step(np.array([1, 0, 0, 0, 1, 0, 0, 0, 0], dtype=dtype))
        steps[np.dtype(dtype).name] = (obs.tobytes(), reward)
    assert len(set(steps.values())) == 1, steps


def test_bad_actions_raise_clear_errors(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan] + [0.0] * 8, np.float32))


def test_bad_arguments_and_scenes_raise_at_the_call():
    with pytest.raises(TypeError, match="colour"):
        gym.make("FlexProbeLanding-v0", colour="red")
    with pytest.raises(ConfigError, match=r"reset: unknown field.*hieght"):
        FlexProbeLanding(overrides={"reset.hieght": [1, 2]})
    with pytest.raises(ConfigError, match="probe.edge_length"):
        FlexProbeLanding(overrides={"scene.probe.edge_length": -1.0})
    with pytest.raises(ConfigError, match="site_angle"):
        FlexProbeLanding(overrides={**SHORT, "reset.site_angle": 10.0})
    with pytest.raises(ValueError, match="render_mode"):
        FlexProbeLanding(render_mode="window", overrides=SHORT)


def test_the_yaml_file_holds_the_defaults():
    assert load_env_config("configs/env_default.yaml") == EnvConfig()


def test_escape_and_time_limit_end_the_episode(env):
    escaping = FlexProbeLanding(overrides={**SHORT, "escape_altitude": 0.01})
    escaping.reset(seed=0)
    _, reward, terminated, truncated, info = escaping.step(np.zeros(9, np.float32))
    assert terminated and not truncated and info["outcome"] == "escaped"
    assert info["reward_terms"]["failure"] == -100.0 and "landing" in info and info["is_success"] is False
    env.reset(seed=0)
    steps = 0
    while True:
        _, _, terminated, truncated, info = env.step(np.zeros(9, np.float32))
        steps += 1
        if terminated or truncated:
            break
        assert "is_success" not in info  # only at the end of an episode (what SB3's success rate counts)
    assert truncated and info["outcome"] == "time_limit" and steps == 6 and info["is_success"] is False


def test_pressing_down_settles_the_probe_and_pays_the_bonus():
    env = FlexProbeLanding(overrides={**SHORT, "time_limit": 15.0, "scene.simulation.rest_duration": 2.0})
    env.reset(seed=0)
    while True:
        _, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0, -1.0] * 3, np.float32))  # 3 N down
        if terminated or truncated:
            break
    assert terminated and info["outcome"] == "settled" and info["reward_terms"]["settle"] == 100.0
    assert info["landing"]["rest_time"] is not None and info["landing"]["overturned"] is False
    assert info["is_success"] is True


def test_the_reward_threshold_separates_the_committed_policy_from_the_passive_probe():
    import json

    threshold = gym.spec("FlexProbeLanding-v0").reward_threshold
    results = json.loads((Path(__file__).resolve().parents[1] / "docs" / "results_ppo50.json").read_text())
    episodes = results["episodes"]
    assert results["summary"]["passive"]["mean_return"] < threshold < results["summary"]["policy"]["mean_return"]
    settled = [e["return"] for c in episodes for e in episodes[c] if e["outcome"] == "settled"]
    other = [e["return"] for c in episodes for e in episodes[c] if e["outcome"] != "settled"]
    assert max(other) < threshold < 0.95 * min(e["return"] for e in episodes["policy"] if e["outcome"] == "settled")
    assert min(settled) > max(other)


@pytest.mark.parametrize("model, dt, descent", [("flexible", 0.01, SHORT["reset.descent_speed"]),
                                                ("rigid", 0.05, [4.5, 5.0])])
def test_a_numerical_failure_truncates_with_the_reason(model, dt, descent):
    # both steps lie far above the model's stable limit; the jets press the probe onto the ground. The rigid probe
    # comes down at 4.5-5 m/s: its first step into the ground ends more than 0.1 m deep, whatever the seed (at
    # 0.05-0.1 m/s its first contact step flings it off the plane, an escape, or sinks it, by the seed)
    env = FlexProbeLanding(overrides={**SHORT, "scene.probe.model": model, "scene.integrator.dt": dt,
                                      "reset.descent_speed": descent, "scene.integrator.unsafe": True,
                                      "scene.integrator.fast_flight": False})
    obs, _ = env.reset(seed=0)
    for _ in range(12):
        obs, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0, -1.0] * 3, np.float32))
        if truncated:
            break
    assert truncated and not terminated and info["outcome"] == "failure" and info["failure"]
    assert np.all(np.isfinite(obs))


def test_a_non_finite_observation_truncates_naming_the_entry(monkeypatch):
    env = FlexProbeLanding(overrides=SHORT)
    before, _ = env.reset(seed=0)
    read = env._read

    def nan_height():
        quantities, elastic = read()
        quantities[0, READINGS["height"]] = np.nan
        return quantities, elastic

    monkeypatch.setattr(env, "_read", nan_height)
    obs, reward, terminated, truncated, info = env.step(np.zeros(9, np.float32))
    assert truncated and not terminated and info["outcome"] == "failure"
    assert info["failure"] == "non-finite observation: ['height']"
    assert np.array_equal(obs, before) and np.isfinite(reward)  # the last finite observation


def test_paper_case_is_deterministic(env):
    paper = FlexProbeLanding(overrides=SHORT, paper_case=True)
    a, _ = paper.reset(seed=0)
    b, _ = paper.reset(seed=99)
    assert a.tobytes() == b.tobytes()


def test_a_given_start_and_site_are_the_episode_s(env):
    """reset(options={"start", "site"}) places the probe there: its first observation is the start seen from the
    site (the centre of mass, offset from the chassis centre by the blocks, aside), the same whatever the seed."""
    drawn, _ = env.reset(seed=3)
    site, frame = env.site.copy(), env.frame.copy()
    start = InitialConfig(position=tuple(site + 0.3 * frame[2] + 0.1 * frame[0]),
                          velocity=tuple(-0.02 * frame[2]), attitude=(1.0, 0.0, 0.0, 0.0),
                          angular_velocity=(0.0, 0.0, 0.0))
    a, _ = env.reset(seed=0, options={"start": start, "site": site})
    b, _ = env.reset(seed=9, options={"start": start, "site": site})
    assert a.tobytes() == b.tobytes() and a.tobytes() != drawn.tobytes()
    np.testing.assert_array_equal(env.site, site)
    com = env.sim.centre_of_mass()[0]
    np.testing.assert_allclose(a[:3], frame @ (com - site), rtol=1e-6)
    np.testing.assert_allclose(a[:3], [0.1, 0.0, 0.3], atol=0.05)
    np.testing.assert_allclose(a[3:6], [0.0, 0.0, -0.02], atol=1e-6)
    obs, *_ = env.step(np.zeros(9, np.float32))
    assert obs[2] < a[2]  # descending


@pytest.mark.parametrize("options, match", [
    ({"start": None, "site": None}, "InitialConfig"), ({"site": [0.0, 0.0, 0.0]}, "exactly 'start'"),
    ({"begin": 1}, "exactly 'start'"), ("far", "off the surface"), ("low", "touches the surface")])
def test_a_bad_given_start_raises_naming_it(env, options, match):
    env.reset(seed=1)
    site, frame = env.site.copy(), env.frame
    above = InitialConfig(position=tuple(site + 0.3 * frame[2]))
    if options == "far":
        options = {"start": above, "site": site + 0.5 * frame[2]}
    elif options == "low":
        options = {"start": InitialConfig(position=tuple(site)), "site": site}
    with pytest.raises(ValueError, match=match):
        env.reset(options=options)


def test_gymnasium_check_env_passes_without_warnings():
    env = gym.make("FlexProbeLanding-v0", render_mode="rgb_array", overrides=SHORT)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_render_rgb_array():
    env = gym.make("FlexProbeLanding-v0", render_mode="rgb_array", overrides=SHORT)
    env.reset(seed=0)
    env.step(np.array([0.0, 0.0, -1.0] * 3, np.float32))
    frame = env.render()
    assert frame.shape == (400, 600, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # a picture, not a blank


def count(frame, colour):
    return int(np.all(frame == np.array(colour, np.uint8), axis=-1).sum())


def test_the_picture_shows_the_probe_on_the_ground_near_it():
    from flexland_env.envs.render import COLOURS

    env = FlexProbeLanding(render_mode="rgb_array", overrides={**SHORT, "time_limit": 15.0,
                                                             "scene.simulation.rest_duration": 2.0})
    env.reset(seed=0)
    frame = env.render()
    assert count(frame, COLOURS["chassis"]) > 300 and count(frame, COLOURS["block"]) >= 3 * 100
    assert 0.1 < count(frame, COLOURS["ground"]) / frame[..., 0].size < 0.6  # the ground near the probe, and sky
    assert count(frame, COLOURS["contact"]) == 0  # released above the ground
    while True:
        *_, terminated, truncated, info = env.step(np.array([0.0, 0.0, -1.0] * 3, np.float32))
        if terminated or truncated:
            break
    assert info["outcome"] == "settled"
    frame = env.render()
    assert count(frame, COLOURS["contact"]) > 0 and count(frame, COLOURS["jet"]) > 50  # touching, jets pressing
    assert 0.1 < count(frame, COLOURS["ground"]) / frame[..., 0].size < 0.6


def test_rgb_array_needs_no_plotting_library():
    import subprocess
    import sys

    code = ("import sys; sys.modules['matplotlib'] = None; import gymnasium as gym, numpy as np, flexland_env; "
            "env = gym.make('FlexProbeLanding-v0', render_mode='rgb_array'); env.reset(seed=0); "
            "print(env.render().shape)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and done.stdout.strip() == "(400, 600, 3)", done.stderr


def test_human_mode_streams_every_step_to_a_rerun_viewer(tmp_path, monkeypatch):
    rr = pytest.importorskip("rerun", reason="the live view needs the viz extra")
    from flexland_env.recording.readback import summarise

    spawned, served = [], []
    monkeypatch.setattr(rr.RecordingStream, "spawn", lambda self, **kw: spawned.append(kw))
    monkeypatch.setattr(rr.RecordingStream, "serve_grpc", lambda self, **kw: served.append(kw) or "rerun+http://x")
    monkeypatch.setenv("DISPLAY", ":0")
    env = gym.make("FlexProbeLanding-v0", render_mode="human", overrides=SHORT)
    env.reset(seed=0)
    env.step(np.zeros(9, np.float32))
    env.close()
    assert len(spawned) == 1 and not served  # the default target starts a viewer
    monkeypatch.delenv("DISPLAY")
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = gym.make("FlexProbeLanding-v0", render_mode="human", overrides=SHORT)
    env.reset(seed=0)
    env.close()
    assert len(spawned) == 1 and len(served) == 1  # no display: the stream is served instead

    env = gym.make("FlexProbeLanding-v0", render_mode="human", render_target="memory", overrides=SHORT)
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(9, np.float32))
    env.reset(seed=1)
    env.step(np.zeros(9, np.float32))
    recording = env.unwrapped._live.recording
    recording.flush()
    path = tmp_path / "live.rrd"
    path.write_bytes(recording.memory.drain_as_bytes())
    env.close()
    entities = summarise(path)
    assert entities["/episode_0/probe/chassis"]["frames"] == 4  # the reset and three steps
    assert entities["/episode_1/probe/chassis"]["frames"] == 2
    for name in ("probe/contacts", "probe/jets", "scalars/energy", "scalars/propellant_left"):
        assert f"/episode_0/{name}" in entities, (name, sorted(entities))
    with pytest.raises(ValueError, match="render_target"):
        FlexProbeLanding(render_mode="human", render_target="file.rrd", overrides=SHORT).reset(seed=0)


def test_the_rigid_readings_agree_with_the_simulator_state_they_describe():
    """The rigid backend's compiled read-out (steppers.landers.read_landers) against the same quantities computed
    from the full point state it writes into the simulator (points, blocks, ledger), as the flexible backend
    reads them (backends.read_simulator)."""
    env = FlexProbeLanding()
    env.reset(seed=5)
    zero = np.zeros(9, dtype=np.float32)
    for _ in range(60):  # into contact, rocking and sliding
        env.step(zero)
        if env.quantity("contact_fraction") > 0 and np.linalg.norm(env.quantity("rate")) > 1e-3:
            break
    assert env.quantity("contact_fraction") > 0
    rigid = env.backend.read(np.array([0]), env.frame[None], env.site[None])[0][0]
    flexible = read_simulator(env.sim, env.frame, env.site)[0][0]  # env.sim: the rigid pose in the point state
    for name in ("position", "velocity", "up", "rate", "height", "kinetic_energy", "speed", "drift"):
        column = READINGS[name]
        np.testing.assert_allclose(rigid[column], flexible[column], rtol=1e-9, atol=1e-12, err_msg=name)
