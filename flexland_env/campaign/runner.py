"""Running a campaign into its folder: on Ray (the default), or in this process.

:func:`run_campaign` runs the chunks a folder is missing (:class:`flexland_env.campaign.store.Store`),
each chunk one Ray task (:func:`flexland_env.campaign.engine.run_landings`), and writes each chunk
as its task finishes. Ray is started in this process with ``workers`` CPUs (default: the machine's),
or joined at ``address`` (``HOST:PORT`` of a running cluster's head, every node with this package
installed); a task takes one CPU, and ``workers`` tasks (default: the cluster's CPUs) run at once. ``workers=0`` runs the chunks one after the other in this process,
without Ray. The results do not depend on any of this: landing i's row depends only on the campaign
and i.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from tqdm import tqdm

from .engine import run_landings
from .schema import Campaign
from .store import Store

_REMOTE = None
#: attempts at starting Ray: on a loaded machine its node may not register within Ray's 30 s.
STARTS = 3


def _remote_task():
    """``run_landings`` as a Ray task of one CPU (made once per process)."""
    global _REMOTE
    if _REMOTE is None:
        import ray

        _REMOTE = ray.remote(num_cpus=1, max_retries=3)(run_landings)
    return _REMOTE


def start_ray(workers: int | None, address: str | None):
    """Start Ray here with ``workers`` CPUs, or join the cluster at ``address``; returns the module and whether
    this call started it (and so must shut it down)."""
    import ray

    if ray.is_initialized():
        return ray, False
    attempt = 1
    while True:
        try:
            if address is None:
                # Ray lowers its workers' priority by 15 by default: the landings are this command's work, so
                # they run at its priority (a cluster's nodes keep their own setting)
                os.environ.setdefault("RAY_worker_niceness", "0")
                ray.init(address="local", num_cpus=workers or os.cpu_count(), include_dashboard=False,
                         log_to_driver=False, logging_level="ERROR", object_store_memory=100 * 2 ** 20)
            else:
                ray.init(address=address, log_to_driver=False, logging_level="ERROR")
            return ray, True
        except Exception as error:  # Ray raises a bare Exception when its node does not register in time
            ray.shutdown()
            if attempt >= STARTS or "timed out during startup" not in str(error):
                raise
            attempt += 1


def run_campaign(campaign: Campaign, out: str | Path, workers: int | None = None, address: str | None = None,
                 progress: bool = True) -> dict:
    """Run what ``out`` is missing of ``campaign`` (see the module docstring); returns what was done:
    ``landings`` run now, ``chunks`` written, ``removed`` (files of a killed run cleaned up), ``wall_s``,
    ``landings_per_s`` and ``table`` (the path of ``landings.parquet``)."""
    store = Store(out, campaign)
    store.check_matches()
    todo, removed = store.missing()
    store.begin()
    began = time.perf_counter()
    total = sum(stop - start for start, stop in todo)
    bar = tqdm(total=campaign.landings, initial=campaign.landings - total, unit="landing", desc=campaign.name,
               disable=not progress, dynamic_ncols=True)
    try:
        if workers == 0:
            for start, stop in todo:
                store.write_chunk(start, stop, run_landings(campaign, start, stop))
                bar.update(stop - start)
        elif todo:
            _run_on_ray(campaign, store, todo, workers, address, bar)
    finally:
        bar.close()
    wall = time.perf_counter() - began
    return {"landings": total, "chunks": len(todo), "removed": removed, "wall_s": wall,
            "landings_per_s": total / wall if wall > 0 else None, "table": str(store.finish())}


def _run_on_ray(campaign: Campaign, store: Store, todo: list, workers: int | None, address: str | None, bar) -> None:
    ray, started = start_ray(workers, address)
    try:
        task = _remote_task()
        # one task in flight per worker: a worker waits for its next task only while the driver writes a chunk
        slots = max(1, int(workers or ray.cluster_resources().get("CPU", 1)))
        pending = list(reversed(todo))
        running: dict = {}
        while pending or running:
            while pending and len(running) < slots:
                start, stop = pending.pop()
                running[task.remote(campaign, start, stop)] = (start, stop)
            done, _ = ray.wait(list(running), num_returns=1)
            for ref in done:
                start, stop = running.pop(ref)
                store.write_chunk(start, stop, ray.get(ref))
                bar.update(stop - start)
    finally:
        if started:
            ray.shutdown()
