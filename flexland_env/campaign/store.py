"""A campaign's output folder: the campaign it runs, and its landings as Parquet chunk files.

    DIR/campaign.yaml                       the campaign (every field, defaults filled in)
    DIR/chunks/landings_<start>_<stop>.parquet   rows start .. stop - 1, one per landing
    DIR/landings.parquet                    every landing, in order (written when the campaign is complete)

Chunk ``k`` holds landings ``k * batch .. min((k + 1) * batch, landings) - 1``. Every file is written
to a temporary name in its folder, flushed to disk and renamed (an atomic replace), so a file under
its final name is always whole; a kill at any moment leaves at most a temporary file, which the next
run removes. Chunks are written with Parquet page checksums and read back with checksum verification:
a chunk that does not read, or whose rows are not exactly its landings with the campaign's columns,
is removed and its landings run again.
"""

from __future__ import annotations

import os
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import yaml

from ..config import ConfigError
from .engine import RUN_COLUMNS, column_types
from .schema import Campaign, build_campaign

ARROW_TYPES = {"f": pa.float64(), "i": pa.int64(), "b": pa.bool_(), "s": pa.string()}


def arrow_schema(campaign: Campaign) -> pa.Schema:
    return pa.schema([(name, ARROW_TYPES[kind]) for name, kind in column_types(campaign).items()])


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write(path: Path, write) -> None:
    """Write ``path`` whole or not at all: ``write(tmp_path)`` writes a temporary file in the same folder,
    which is flushed to disk and renamed over ``path``."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    _fsync_dir(path.parent)


class Store:
    """The output folder ``root`` of ``campaign`` (see the module docstring)."""

    def __init__(self, root: str | Path, campaign: Campaign):
        self.root, self.campaign = Path(root), campaign
        self.chunks = self.root / "chunks"
        self.schema = arrow_schema(campaign)

    # ------------------------------------------------------------------ the campaign
    @staticmethod
    def stored_campaign(root: str | Path) -> Campaign:
        """The campaign a folder holds (``ConfigError`` when it holds none)."""
        path = Path(root) / "campaign.yaml"
        if not path.is_file():
            raise ConfigError(f"{root}: not a campaign folder (no campaign.yaml)")
        return build_campaign(yaml.safe_load(path.read_text()), str(path))

    def check_matches(self) -> None:
        """Refuse a folder that holds another campaign (one that differs in more than ``landings``), naming
        the first field that differs; nothing is written."""
        path = self.root / "campaign.yaml"
        if not path.exists():
            if self.root.exists() and any(self.root.iterdir()):
                raise ConfigError(f"--out {self.root}: exists and is not a campaign folder (no campaign.yaml); "
                                  f"give a new or empty folder")
            return
        old = self.stored_campaign(self.root).as_dict()
        new = self.campaign.as_dict()
        for field in new:
            if field != "landings" and old.get(field) != new[field]:
                raise ConfigError(f"{field}: the campaign in {path} has {old.get(field)!r}, this one {new[field]!r}; "
                                  f"a folder holds one campaign (only 'landings' may change on a resume)")
        if old["batch"] != new["batch"]:
            raise ConfigError("batch: differs from the folder's")

    def begin(self) -> None:
        """Create the folder and write the campaign (its ``landings`` the new count)."""
        self.chunks.mkdir(parents=True, exist_ok=True)
        text = yaml.safe_dump(self.campaign.as_dict(), sort_keys=False)
        atomic_write(self.root / "campaign.yaml", lambda tmp: tmp.write_text(text))

    # ------------------------------------------------------------------ chunks
    def ranges(self) -> list[tuple[int, int]]:
        """Every chunk's landing range, in order."""
        n, b = self.campaign.landings, self.campaign.batch
        return [(start, min(start + b, n)) for start in range(0, n, b)]

    def chunk_path(self, start: int, stop: int) -> Path:
        return self.chunks / f"landings_{start:07d}_{stop:07d}.parquet"

    def read_chunk(self, start: int, stop: int) -> pa.Table | None:
        """Chunk ``start .. stop`` if it is whole and right (its landings, the campaign's columns), else None."""
        try:
            table = pq.read_table(self.chunk_path(start, stop), page_checksum_verification=True)
        except (OSError, pa.ArrowException):
            return None
        if table.schema != self.schema or table.column("landing").to_pylist() != list(range(start, stop)):
            return None
        return table

    def missing(self) -> tuple[list[tuple[int, int]], list[str]]:
        """The chunk ranges still to run, and what was removed: temporary files of a killed run, and chunks
        that are corrupt or partial. (Chunks of another landing count are left as they are.)"""
        removed = []
        if not self.chunks.exists():
            return self.ranges(), removed
        for path in sorted(self.chunks.glob(".*.tmp")):
            path.unlink()
            removed.append(path.name)
        todo = []
        for start, stop in self.ranges():
            path = self.chunk_path(start, stop)
            if path.exists() and self.read_chunk(start, stop) is None:
                path.unlink()
                removed.append(f"{path.name} (corrupt or partial)")
            if not path.exists():
                todo.append((start, stop))
        return todo, removed

    def write_chunk(self, start: int, stop: int, columns: dict) -> None:
        """Write landings ``start .. stop - 1`` (a dict of column lists) as one chunk, atomically."""
        table = pa.Table.from_pydict(columns, schema=self.schema)
        atomic_write(self.chunk_path(start, stop),
                     lambda tmp: pq.write_table(table, tmp, write_page_checksum=True, compression="zstd"))

    def table(self) -> pa.Table:
        """Every landing of the campaign, in order (``ConfigError`` when some are missing)."""
        tables = []
        for start, stop in self.ranges():
            table = self.read_chunk(start, stop)
            if table is None:
                raise ConfigError(f"{self.root}: landings {start}-{stop - 1} are missing or corrupt; run the campaign "
                                  f"again to complete it")
            tables.append(table)
        return pa.concat_tables(tables)

    def finish(self) -> Path:
        """Write ``landings.parquet`` (every landing, in order) and return its path."""
        table = self.table()
        path = self.root / "landings.parquet"
        atomic_write(path, lambda tmp: pq.write_table(table, tmp, write_page_checksum=True, compression="zstd"))
        return path


def landing_columns(table: pa.Table) -> pa.Table:
    """``table`` without the run columns (what is identical between runs of one campaign)."""
    return table.drop_columns([c for c in RUN_COLUMNS if c in table.column_names])
