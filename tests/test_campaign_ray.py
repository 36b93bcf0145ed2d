"""Campaigns on Ray: a local instance, a kill -9 and resume, a two-node cluster; each table equal to the
plain loop's, every landing column, every bit."""

import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
import yaml

pytest.importorskip("ray")

from flexland_env.campaign import build_campaign  # noqa: E402
from flexland_env.campaign.store import Store, landing_columns  # noqa: E402

from test_campaign import small  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _env() -> dict:
    return {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
            "RAY_USAGE_STATS_ENABLED": "0"}


def _cli(*args, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "flexland_env.campaign", *args], env=_env(), cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True,
                            **kwargs)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The campaign of 12 landings in 6 chunks run by the plain loop in a process of its own (as the Ray runs
    are), and its landing table."""
    data = small(landings=12, batch=2, time_limit=30.0)
    folder = tmp_path_factory.mktemp("plain")
    path = folder / "campaign.yaml.in"
    path.write_text(yaml.safe_dump(data))
    campaign = build_campaign(data)
    run = _cli("run", str(path), "--out", str(folder / "run"), "--workers", "0", "--quiet")
    output, _ = run.communicate(timeout=900)
    assert run.returncode == 0, output
    return path, campaign, landing_columns(Store(folder / "run", campaign).table())


def _table(campaign, out):
    return landing_columns(Store(out, campaign).table())


def test_local_ray_with_two_workers_gives_the_plain_loops_table(reference, tmp_path):
    path, campaign, table = reference
    run = _cli("run", str(path), "--out", str(tmp_path / "ray"), "--workers", "2", "--quiet")
    output, _ = run.communicate(timeout=900)
    assert run.returncode == 0, output
    assert _table(campaign, tmp_path / "ray").equals(table)
    workers = set(Store(tmp_path / "ray", campaign).table().column("worker").to_pylist())
    assert len(workers) == 2, workers


def test_kill_9_at_a_random_moment_then_resume_gives_the_same_table(reference, tmp_path):
    path, campaign, table = reference
    out = tmp_path / "killed"
    chunks = out / "chunks"
    run = _cli("run", str(path), "--out", str(out), "--workers", "1", "--quiet")
    # a random moment after a random number of the 6 chunks (1 to 4) is written: a chunk takes a fraction of a
    # second, so the kill falls while the next one is being computed or written
    draw = random.Random(os.getpid())
    target = draw.randint(1, 4)
    deadline = time.monotonic() + 600
    while not (chunks.exists() and len(list(chunks.glob("landings_*.parquet"))) >= target):
        assert run.poll() is None and time.monotonic() < deadline, run.communicate()[0]
        time.sleep(0.01)
    time.sleep(draw.uniform(0.0, 0.05))
    os.killpg(run.pid, signal.SIGKILL)  # the driver and the Ray processes it started
    run.wait()
    written = sorted(p.name for p in chunks.glob("landings_*.parquet"))
    assert 0 < len(written) < 6, f"the kill should have come mid-campaign: {written}"
    resumed = _cli("run", str(path), "--out", str(out), "--workers", "1", "--quiet")
    output, _ = resumed.communicate(timeout=900)
    assert resumed.returncode == 0, output
    done = yaml.safe_load(output.strip().splitlines()[-1])
    assert done["landings"] == 12 - 2 * len(written)  # only what was missing
    assert _table(campaign, out).equals(table)


def _free_ports(n: int) -> list[int]:
    sockets = [socket.socket() for _ in range(n)]
    for s in sockets:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in sockets]
    for s in sockets:
        s.close()
    return ports


def test_two_node_cluster_through_address_gives_the_plain_loops_table(reference, tmp_path):
    path, campaign, table = reference
    ray = str(Path(sys.executable).with_name("ray"))
    temp = tempfile.mkdtemp(prefix="rc")  # short: Ray's socket paths live under it
    gcs, client, head_manager, worker_manager, head_objects, worker_objects, head_agent, worker_agent, \
        head_metrics, worker_metrics, head_grpc, worker_grpc, head_runtime, worker_runtime = _free_ports(14)
    common = ["--num-cpus", "1", "--block", "--disable-usage-stats", "--object-store-memory", str(80 * 2 ** 20)]
    head = subprocess.Popen([ray, "start", "--head", "--node-ip-address", "127.0.0.1", "--port", str(gcs),
                             "--ray-client-server-port", str(client), "--include-dashboard", "false",
                             "--temp-dir", temp, "--node-manager-port", str(head_manager),
                             "--object-manager-port", str(head_objects), "--dashboard-agent-listen-port",
                             str(head_agent), "--metrics-export-port", str(head_metrics),
                             "--dashboard-agent-grpc-port", str(head_grpc),
                             "--runtime-env-agent-port", str(head_runtime), *common],
                            env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    nodes = [head]
    try:
        address = f"127.0.0.1:{gcs}"
        time.sleep(8)
        nodes.append(subprocess.Popen([ray, "start", "--address", address, "--node-ip-address", "127.0.0.1",
                                       "--node-manager-port", str(worker_manager), "--object-manager-port",
                                       str(worker_objects), "--dashboard-agent-listen-port", str(worker_agent),
                                       "--metrics-export-port", str(worker_metrics), "--dashboard-agent-grpc-port",
                                       str(worker_grpc), "--runtime-env-agent-port", str(worker_runtime), *common],
                                      env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      start_new_session=True))
        deadline = time.monotonic() + 120
        while True:
            status = subprocess.run([ray, "status", "--address", address], env=_env(), capture_output=True, text=True)
            if status.stdout.count("node_") >= 2 and "2.0 CPU" in status.stdout.replace("0.0/2.0 CPU", "2.0 CPU"):
                break
            assert time.monotonic() < deadline, status.stdout + status.stderr
            time.sleep(2)
        run = _cli("run", str(path), "--out", str(tmp_path / "cluster"), "--address", address, "--quiet")
        output, _ = run.communicate(timeout=900)
        assert run.returncode == 0, output
        assert _table(campaign, tmp_path / "cluster").equals(table)
        node_ids = {w.split(":")[0] for w in Store(tmp_path / "cluster", campaign).table().column("worker").to_pylist()}
        assert len(node_ids) == 2, f"both nodes should have run tasks: {node_ids}"
    finally:
        for node in reversed(nodes):
            if node.poll() is None:
                os.killpg(node.pid, signal.SIGTERM)
        for node in nodes:
            try:
                node.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(node.pid, signal.SIGKILL)
