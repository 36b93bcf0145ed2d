"""The ``flexland`` command: every subcommand's help, one-line errors with exit status 2 that write
nothing, the campaign forwarding, and the thin wrappers (``scripts/*.py``, ``python -m agents.*``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import types
from pathlib import Path

import pytest

from flexland_env.cli import COMMANDS, main

ROOT = Path(__file__).resolve().parents[1]


def test_top_level_help_lists_every_command_and_the_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    for name in (*COMMANDS, "campaign"):
        assert name in out
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.startswith("flexland 0.1.0")


@pytest.mark.parametrize("command", [c for c in COMMANDS if c != "bench"] + ["bench env"])
def test_every_command_has_help_with_its_defaults(command, capsys):
    with pytest.raises(SystemExit) as stop:
        main([*command.split(), "--help"])
    assert stop.value.code == 0
    out = " ".join(capsys.readouterr().out.split())  # argparse wraps the help to the terminal's width
    assert "usage: flexland" in out
    if command in ("land", "passive", "evaluate", "train"):
        assert "--set FIELD=VALUE" in out and "--json [FILE]" in out
    if command in ("land", "passive", "evaluate"):
        assert "--rerun FILE.rrd" in out
    if command == "land":
        assert "(default: paper_silicone)" in out
    if command == "passive":
        assert "(default: 20)" in out


BAD_INPUTS = [
    (["land", "--set", "probe.matrial=steel"], "did you mean 'material'"),
    (["land", "--set", "simulation.duration=true"], "simulation.duration=True: must be a number"),
    (["land", "--config", "nope.yaml"], "scene file not found: nope.yaml"),
    (["land", "--json", "no/such/folder/out.json"], "--json no/such/folder/out.json: the folder"),
    (["land", "--shape", "bennu"], "--shape bennu: neither a built-in body (bennu-radar, synthetic-bennu-top)"),
    (["passive", "--config", "nope.yaml"], "env config file not found: nope.yaml"),
    (["passive", "--set", "time_limt=3"], "env config: unknown field 'time_limt' (did you mean 'time_limit'?)"),
    (["passive", "--set", "scene.probe.matrial=x"], "env config: scene: probe: unknown field 'matrial'"),
    (["evaluate", "--policy", "ppo50", "--set", "time_limt=3"], "env config: unknown field 'time_limt'"),
    (["evaluate", "--policy", "ppo50", "--set", "time_limit"], "expected FIELD=VALUE"),
    (["evaluate", "--policy", "nothing_here"], "no such policy directory"),
    (["train", "--set", "env.overrides.time_limt=3"], "env config: unknown field 'time_limt'"),
    (["train", "--set", "ppo.gama=0.9", "--set", "n_envs=true"], "2 errors"),
    (["view", "missing.rrd"], "missing.rrd: no such recording"),
]


@pytest.mark.parametrize(("argv", "message"), BAD_INPUTS, ids=[" ".join(a[:3]) for a, _ in BAD_INPUTS])
def test_bad_input_gives_one_line_status_2_and_writes_nothing(argv, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    status = main(argv)
    err = capsys.readouterr().err
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"flexland {argv[0]}: error: "), err
    assert message in lines[0], lines[0]
    assert list(tmp_path.iterdir()) == [], "nothing is written on a bad input"


def test_campaign_forwards_its_arguments(monkeypatch):
    seen = {}
    package = types.ModuleType("flexland_env.campaign")
    package.__path__ = []
    module = types.ModuleType("flexland_env.campaign.cli")
    module.main = lambda argv: seen.setdefault("argv", argv) and 7
    monkeypatch.setitem(sys.modules, "flexland_env.campaign", package)
    monkeypatch.setitem(sys.modules, "flexland_env.campaign.cli", module)
    assert main(["campaign", "run", "--until", "3", "x.yaml"]) == 7
    assert seen["argv"] == ["run", "--until", "3", "x.yaml"]


def test_campaign_without_its_extra_says_so(monkeypatch, capsys):
    for name in ("flexland_env.campaign", "flexland_env.campaign.cli"):  # import fails as when not installed,
        monkeypatch.setitem(sys.modules, name, None)                     # whatever an earlier test imported
    assert main(["campaign", "run"]) == 2
    err = capsys.readouterr().err
    assert "campaign extra" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("wrapper", [["scripts/land.py"], ["scripts/bench.py"], ["scripts/reproduce_paper.py"],
                                     ["-m", "agents.passive"], ["-m", "agents.evaluate"], ["-m", "agents.train_ppo"],
                                     ["-m", "flexland_env.cli", "land"]])
def test_wrappers_run_the_same_command(wrapper):
    done = subprocess.run([sys.executable, *wrapper, "--help"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "usage: flexland" in done.stdout


def test_rerun_serve_streams_a_landing_live(tmp_path):
    pytest.importorskip("rerun", reason="the live view needs the viz extra")
    done = subprocess.run([sys.executable, "-m", "flexland_env.cli", "land", "--until", "0.3", "--no-progress",
                           "--rerun", "serve", "--json", "land.json"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=600, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr[-2000:]
    assert "serving the recording at rerun+http://" in done.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["land.json"]  # streamed, no file


@pytest.mark.parametrize(("shape", "asteroid", "synthetic"), [(None, "bennu-radar", False),
                                                               ("synthetic-bennu-top", "synthetic-bennu-top", True)])
def test_land_says_which_body_it_lands_on(shape, asteroid, synthetic, capsys):
    """The main job lands on the Bennu radar model unless --shape names another body; the JSON names it."""
    argv = ["land", "--until", "0.2", "--no-progress", "--json", "-"] + (["--shape", shape] if shape else [])
    assert main(argv) == 0
    report = json.loads(capsys.readouterr().out)
    assert (report["asteroid"], report["asteroid_synthetic"], report["asteroid_source"]) == (asteroid, synthetic,
                                                                                            "builtin")


def test_bench_shell_times_every_kernel_on_a_coarse_chassis(capsys):
    # every kernel of the table is called through the compiled timing loop (the Koiter ones with their grouped
    # arrays), so a kernel the loop cannot call fails here
    assert main(["bench", "shell", "--edges", "0.3", "--calls", "2", "--repeats", "1"]) == 0
    row = json.loads(capsys.readouterr().out)["chassis"]["edge_0.3"]
    for kernel in ("membrane_forces", "bending_forces", "koiter_director_forces", "koiter_average_forces",
                   "koiter_director_hessian", "hinge_hessian"):
        assert row[f"{kernel}_us"] > 0.0, kernel
