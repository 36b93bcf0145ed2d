"""Reading a recording back with rerun-sdk's own reader (``rerun.chunk.RrdReader``), for checks and summaries."""

from __future__ import annotations

import numpy as np

from .stream import TIMELINE, import_rerun


def read_chunks(path) -> list:
    """Every chunk of the first recording in ``path`` (also a file whose writer never finished)."""
    import_rerun()
    from rerun.chunk import RrdReader

    return list(RrdReader(str(path)).stream())


def summarise(path) -> dict:
    """Per entity path: ``static`` (bool), ``frames`` (rows on ``sim_time``), ``times`` [s] (sorted
    ``sim_time`` values), ``components`` (sorted names)."""
    out: dict = {}
    for chunk in read_chunks(path):
        batch = chunk.to_record_batch()
        entry = out.setdefault(chunk.entity_path, {"static": False, "frames": 0, "times": [], "components": set()})
        entry["components"].update(n for n in batch.schema.names if ":" in n)
        if chunk.is_static:
            entry["static"] = True
        elif TIMELINE in batch.schema.names:
            times = batch.column(TIMELINE).cast("int64").to_numpy()
            entry["frames"] += len(times)
            entry["times"].extend((times * 1e-9).tolist())
    for entry in out.values():
        entry["times"] = sorted(entry["times"])
        entry["components"] = sorted(entry["components"])
    return out


def values(path, entity: str, component: str) -> list:
    """The values of ``component`` (e.g. ``"Mesh3D:vertex_positions"``) logged to ``entity`` on
    ``sim_time``, in time order, each as a NumPy array (text as a 0-d string array)."""
    rows = []
    for chunk in read_chunks(path):
        if chunk.entity_path != entity or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        if component not in batch.schema.names:
            continue
        times = batch.column(TIMELINE).cast("int64").to_numpy()
        for t, value in zip(times, batch.column(component).to_pylist()):
            if value is not None:
                rows.append((int(t), np.array(value)))
    rows.sort(key=lambda r: r[0])
    return [v for _, v in rows]
