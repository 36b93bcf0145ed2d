"""Landing campaigns: distributions, the campaign file, the engine's rows, the chunk store, the report."""

import math

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from flexland_env.campaign import build_campaign, load_campaign
from flexland_env.campaign.cli import main
from flexland_env.campaign.distributions import parse_distribution, unit_design
from flexland_env.campaign.engine import RUN_COLUMNS, draws, run_landings
from flexland_env.campaign.report import ELLIPSE_SHARE, ellipse, summarise, wilson, write_report
from flexland_env.campaign.runner import run_campaign
from flexland_env.campaign.store import Store, landing_columns
from flexland_env.config import ConfigError

#: a small, fast rigid campaign: 40 s landings, the scene's contact drawn (so landings fall in several groups).
SMALL = {
    "name": "small", "model": {"probe": "rigid", "edge_length": 0.15},
    "scene": {"integrator": {"safety": 0.7}, "simulation": {"rest_speed": 0.003, "rest_duration": 5.0}},
    "landings": 6, "seed": 3, "time_limit": 40.0, "batch": 2, "outcomes": {"success_radius": 1.5},
    "parameters": {
        "site.angle": {"uniform": [0.0, 20.0]}, "site.azimuth": {"uniform": [0.0, 360.0]},
        "release.height": {"uniform": [0.2, 0.4]}, "release.x": {"normal": [0.0, 0.2]},
        "release.vz": {"uniform": [-0.1, -0.05]}, "attitude.tilt": {"uniform": [0.0, 10.0]},
        "attitude.yaw": {"uniform": [0.0, 360.0]},
        "scene.contact.restitution": {"choice": [0.2, 0.4]},
        "scene.contact.friction": {"normal": [0.6, 0.1], "within": [0.3, 0.9]},
    },
}


def small(**changes) -> dict:
    return {**yaml.safe_load(yaml.safe_dump(SMALL)), **changes}


# ------------------------------------------------------------------ distributions and designs
def test_distribution_values_follow_their_inverse_cdfs():
    uniform = parse_distribution("p", {"uniform": [2.0, 4.0]})
    assert uniform.value(0.25) == pytest.approx(2.5)
    log = parse_distribution("p", {"log_uniform": [1e7, 1e9]})
    assert log.value(0.5) == pytest.approx(1e8)
    normal = parse_distribution("p", {"normal": [1.0, 2.0]})
    assert normal.value(0.975) == pytest.approx(1.0 + 2.0 * 1.959964, rel=1e-6)
    truncated = parse_distribution("p", {"normal": [0.6, 0.1], "within": [0.5, 0.9]})
    values = [truncated.value(u) for u in np.linspace(0.001, 0.999, 200)]
    assert min(values) >= 0.5 and max(values) <= 0.9 and values == sorted(values)
    assert truncated.value(0.5) > 0.6  # cut more below the mean than above: the median moves up
    choice = parse_distribution("p", {"choice": ["a", "b", "c"], "weights": [1, 0, 3]})
    rng = np.random.default_rng(0)
    picks = [choice.value(u) for u in rng.random(4000)]
    assert "b" not in picks and picks.count("a") / 4000 == pytest.approx(0.25, abs=0.03)


@pytest.mark.parametrize("spec, field", [
    ({"uniform": [3.0, 1.0]}, "p.uniform"), ({"normal": [0.0, -1.0]}, "p.normal"),
    ({"log_uniform": [0.0, 1.0]}, "p.log_uniform"), ({"choice": []}, "p.choice"),
    ({"uniform": [0, 1], "within": [0, 1]}, "p.within"), ({"gauss": [0, 1]}, "p="),
    ({"normal": [0, 1], "within": [1, 0]}, "p.within"), ([1, 2], "p="),
])
def test_bad_distributions_fail_naming_the_field(spec, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        parse_distribution("p", spec)


def test_sobol_design_is_salib_saltelli_and_each_row_depends_only_on_its_index():
    from SALib.sample import sobol

    problem = {"num_vars": 3, "names": ["a", "b", "c"], "bounds": [[0.0, 1.0]] * 3}
    reference = sobol.sample(problem, 16, calc_second_order=False, seed=5)
    assert np.array_equal(unit_design("sobol", 5, ["a", "b", "c"], 0, 80), reference)
    assert np.array_equal(unit_design("sobol", 5, ["a", "b", "c"], 17, 23), reference[17:23])
    assert np.array_equal(unit_design("sobol", 5, ["c", "a", "b"], 0, 80), reference[:, [2, 0, 1]])
    random = unit_design("random", 5, ["a", "b", "c"], 0, 10)
    assert np.array_equal(unit_design("random", 5, ["a", "b", "c"], 7, 9), random[7:9])
    assert np.array_equal(unit_design("random", 5, ["b", "a"], 0, 10), random[:, [1, 0]])  # own streams
    assert not np.array_equal(unit_design("random", 6, ["a", "b", "c"], 0, 10), random)
    assert 0.0 < random.min() and random.max() < 1.0 and np.unique(random).size == random.size


# ------------------------------------------------------------------ the campaign file
@pytest.mark.parametrize("change, field", [
    ({"landings": 0}, "landings"), ({"typo": 1}, "unknown field"), ({"sampling": "lhs"}, "sampling"),
    ({"model": {"probe": "elastic"}}, "model.probe"), ({"time_limit": -1}, "time_limit"),
    ({"outcomes": {"success_radius": 0}}, "outcomes.success_radius"),
    ({"parameters": {"release.speed": 1.0}}, "parameters.release.speed"),
    ({"parameters": {"scene.contact.restitution": {"normal": [0.3, 0.2]}}}, "parameters.scene.contact.restitution"),
    ({"parameters": {"scene.contact.frictoin": 0.5}}, "frictoin"),
    ({"parameters": {"release.height": {"uniform": [-0.1, 0.3]}}}, "parameters.release.height"),
    ({"landers_class": "flexland_env.dynamics.steppers.landers:Nothing"}, "landers_class"),
])
def test_bad_campaigns_fail_at_load_naming_the_field(change, field):
    with pytest.raises(ConfigError, match=field):
        build_campaign(small(**change))


def test_set_overrides_fields_and_parameters(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(SMALL))
    campaign = load_campaign(path, {"landings": 40, "seed": 7, "parameters.release.height": {"uniform": [0.3, 0.5]}})
    assert (campaign.landings, campaign.seed) == (40, 7)
    assert campaign.parameters["release.height"].args == (0.3, 0.5)
    assert campaign.parameters["release.vx"].describe() == 0.0  # a default release parameter, constant


def test_cli_bad_input_prints_one_line_exits_2_and_writes_nothing(tmp_path, capsys):
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(small(batch=0)))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--workers", "0", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "batch=0" in err[0]
    assert main(["run", str(path), "--out", str(out), "--set", "batch=2", "--set", "seed=-1"]) == 2
    assert "seed=-1" in capsys.readouterr().err
    assert not out.exists()
    assert main(["report", str(tmp_path / "nothing")]) == 2


# ------------------------------------------------------------------ the engine
@pytest.fixture(scope="module")
def campaign():
    return build_campaign(small())


@pytest.fixture(scope="module")
def rows(campaign):
    return run_landings(campaign, 0, campaign.landings)


def test_landing_rows_do_not_depend_on_the_chunks_they_ran_in(campaign, rows):
    split = {k: run_landings(campaign, 0, 1)[k] + run_landings(campaign, 1, 4)[k] + run_landings(campaign, 4, 6)[k]
             for k in rows}
    for name in rows:
        if name not in RUN_COLUMNS:
            assert split[name] == rows[name], name
    assert rows["landing"] == list(range(6))


def test_landing_rows_hold_the_draws_and_consistent_outcomes(campaign, rows):
    assert [d["release.height"] for d in draws(campaign, 0, 6)] == rows["release.height"]
    assert set(rows["scene.contact.restitution"]) <= {0.2, 0.4}
    for k in range(6):
        outcome = rows["outcome"][k]
        assert outcome in ("settled", "overturned", "escaped", "time_limit")
        assert (rows["rest_time"][k] is not None) == (outcome in ("settled", "overturned"))
        assert rows["first_contact_time"][k] is not None and rows["contact_spells"][k] >= 1
        assert rows["duration"][k] <= campaign.time_limit + 1e-9
        if outcome == "time_limit":
            assert rows["duration"][k] == pytest.approx(campaign.time_limit)
        if rows["success"][k]:
            assert outcome == "settled" and rows["distance_from_site"][k] <= 1.5
            assert math.hypot(rows["rest_x"][k], rows["rest_y"][k]) == pytest.approx(rows["distance_from_site"][k])


def test_landing_rows_do_not_depend_on_the_blas_threads_the_body_was_built_on(monkeypatch):
    """The scenes' body is built once per process and shared (Asteroid.from_config): whether a process first built it
    on two BLAS threads (as the env's simulators do outside a campaign) or on one, the landings' rows are the same
    bits."""
    from threadpoolctl import threadpool_limits

    from flexland_env.asteroid import body
    from flexland_env.dynamics.scene import SceneModel

    campaign = build_campaign(small(landings=2, batch=2, time_limit=20.0))
    tables = []
    for threads in (2, 1):
        monkeypatch.setattr(body, "_BUILT", {})
        with threadpool_limits(limits=threads, user_api="blas"):
            SceneModel(campaign.load_scene())  # the body is built here, on this many BLAS threads
        rows = run_landings(campaign, 0, 2)
        tables.append({name: column for name, column in rows.items() if name not in RUN_COLUMNS})
    assert tables[0] == tables[1]


def test_a_landing_that_fails_is_a_row_not_a_crash():
    campaign = build_campaign(small(landings=2, batch=2, parameters={
        **SMALL["parameters"], "release.height": {"choice": [0.6, 0.001]}, "attitude.tilt": 20.0}))
    out = run_landings(campaign, 0, 2)
    low = [k for k in range(2) if out["release.height"][k] == 0.001]
    assert low, "the draw should give the low release once"
    for k in range(2):
        if k in low:
            assert out["outcome"][k] == "failure" and "touches the surface" in out["failure"][k]
        else:
            assert out["outcome"][k] != "failure" and out["failure"][k] is None


# ------------------------------------------------------------------ the store
def test_store_resumes_and_redoes_a_corrupt_chunk(campaign, rows, tmp_path):
    out = tmp_path / "run"
    done = run_campaign(campaign, out, workers=0, progress=False)
    assert done["landings"] == 6 and done["chunks"] == 3
    store = Store(out, campaign)
    first = landing_columns(store.table())
    assert first.to_pydict() == landing_columns(pq.read_table(out / "landings.parquet")).to_pydict()
    assert first.column("outcome").to_pylist() == rows["outcome"]
    chunk = store.chunk_path(2, 4)
    data = chunk.read_bytes()
    chunk.write_bytes(data[: len(data) // 2])  # a partial chunk
    (out / "chunks" / ".landings_0000004_0000006.parquet.123.tmp").write_bytes(b"killed")
    again = run_campaign(campaign, out, workers=0, progress=False)
    assert again["landings"] == 2 and again["chunks"] == 1
    assert "landings_0000002_0000004.parquet (corrupt or partial)" in again["removed"]
    assert landing_columns(store.table()).equals(first)
    assert run_campaign(campaign, out, workers=0, progress=False)["landings"] == 0  # nothing twice


def test_store_refuses_another_campaign_and_extends_to_more_landings(campaign, tmp_path):
    out = tmp_path / "run"
    run_campaign(campaign, out, workers=0, progress=False)
    with pytest.raises(ConfigError, match="seed"):
        run_campaign(build_campaign(small(seed=4)), out, workers=0, progress=False)
    more = build_campaign(small(landings=8))
    done = run_campaign(more, out, workers=0, progress=False)
    assert done["landings"] == 2
    assert Store(out, more).table().column("landing").to_pylist() == list(range(8))


# ------------------------------------------------------------------ the report
def test_wilson_intervals_match_newcombes_table():
    # Newcombe (1998), Statistics in Medicine 17:857, Table I, method 3 (score interval without correction)
    for (k, n), (low, high) in {(81, 263): (0.2553, 0.3662), (15, 148): (0.0624, 0.1605),
                                (0, 20): (0.0, 0.1611), (1, 29): (0.0061, 0.1718)}.items():
        w = wilson(k, n)
        assert (w["low"], w["high"]) == pytest.approx((low, high), abs=5e-5)
        assert w["method"] == "wilson"


def test_two_sigma_ellipse_of_a_normal_sample():
    rng = np.random.default_rng(1)
    cov = np.array([[4.0, 1.2], [1.2, 1.0]])
    points = rng.multivariate_normal([1.0, -2.0], cov, 20000)
    e = ellipse(points)
    values = np.linalg.eigvalsh(cov)
    assert e["semi_major"] == pytest.approx(2 * math.sqrt(values[1]), rel=0.02)
    assert e["semi_minor"] == pytest.approx(2 * math.sqrt(values[0]), rel=0.02)
    assert e["inside"] == pytest.approx(ELLIPSE_SHARE, abs=0.01)
    major = np.linalg.eigh(cov)[1][:, 1]
    assert e["angle_deg"] == pytest.approx(math.degrees(math.atan2(major[1], major[0])) % 180, abs=1.5)


def test_sobol_sensitivity_finds_the_parameter_an_output_depends_on():
    campaign = build_campaign(small(sampling="sobol", landings=11 * 64))
    values = draws(campaign, 0, campaign.landings)
    height = np.array([v["release.height"] for v in values])
    columns = {name: [v[name] for v in values] for name in campaign.parameters}
    columns.update({"landing": list(range(len(values))), "success": list(height > 0.3),
                    "contact_spells": [1] * len(values), "duration": list(10 * height),
                    "distance_from_site": list(np.array([v["release.x"] for v in values]) ** 2)})
    s = summarise.__globals__["sensitivity"](campaign, columns)
    assert s["method"] == "sobol"
    duration = s["outputs"]["duration"]
    assert duration["release.height"]["S1"] == pytest.approx(1.0, abs=0.1)
    assert all(abs(duration[n]["ST"]) < 0.05 for n in campaign.drawn if n != "release.height")
    assert s["outputs"]["distance_from_site"]["release.x"]["ST"] == pytest.approx(1.0, abs=0.1)
    assert "note" in s["outputs"]["contact_spells"]


def test_report_writes_summary_and_figures(campaign, tmp_path):
    out = tmp_path / "run"
    run_campaign(campaign, out, workers=0, progress=False)
    summary = write_report(out)
    assert (out / "summary.json").is_file()
    assert {p.name for p in (out / "figures").iterdir()} == {"dispersion.png", "cdfs.png", "sensitivity.png"}
    p = summary["probabilities"]
    assert sum(p[o]["k"] for o in ("settled", "overturned", "escaped", "time_limit", "failure")) == 6
    assert p["success"]["interval"]["method"] == "wilson"
    assert p["success"]["interval"]["low"] <= p["success"]["p"] <= p["success"]["interval"]["high"]


def test_pawn_sensitivity_puts_the_parameter_an_output_depends_on_above_the_dummy():
    campaign = build_campaign(small(landings=600))
    values = draws(campaign, 0, campaign.landings)
    height = np.array([v["release.height"] for v in values])
    columns = {name: [v[name] for v in values] for name in campaign.parameters}
    columns.update({"landing": list(range(len(values))), "success": list(height > 0.3),
                    "contact_spells": [1] * len(values), "duration": list(10 * height),
                    "distance_from_site": list(np.array([v["scene.contact.restitution"] for v in values]))})
    s = summarise.__globals__["sensitivity"](campaign, columns)
    assert s["method"] == "pawn"
    for out, parameter in (("duration", "release.height"), ("success", "release.height"),
                           ("distance_from_site", "scene.contact.restitution")):
        indices = s["outputs"][out]
        noise = indices["(dummy)"]["median"]
        assert indices[parameter]["median"] > 0.4 > 2 * noise
        assert all(indices[n]["median"] < 2 * noise + 0.05 for n in campaign.drawn if n != parameter), out


# ------------------------------------------------------------------ the policy controller
def test_a_policy_campaign_runs_and_its_rows_depend_only_on_the_landing():
    """The committed policy flies two landings; their rows are the same bits when run again, alone or together,
    and the policy's landings are not the passive probe's."""
    pytest.importorskip("stable_baselines3")
    data = small(landings=2, batch=2, time_limit=20.0, controller="policy ppo50")
    campaign = build_campaign(data)
    assert campaign.policy == "ppo50"
    together = run_landings(campaign, 0, 2)
    alone = {k: run_landings(campaign, 0, 1)[k] + run_landings(campaign, 1, 2)[k] for k in together}
    passive = run_landings(build_campaign(small(landings=2, batch=2, time_limit=20.0)), 0, 2)
    for name in together:
        if name not in RUN_COLUMNS:
            assert alone[name] == together[name], name
    assert all(o in ("settled", "overturned", "escaped", "time_limit") for o in together["outcome"])
    assert together["end_x"] != passive["end_x"]


@pytest.mark.parametrize("controller, match", [("policy", "controller"), ("policy nothing_here", "nothing_here"),
                                               ("passive ppo50", "controller"), ("pid", "controller")])
def test_a_bad_controller_fails_at_load_naming_the_field(controller, match):
    with pytest.raises(ConfigError, match=match):
        build_campaign(small(controller=controller))
