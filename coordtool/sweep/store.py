"""DIR/sweep.parquet written incrementally: atomic part files, compacted into one file."""

from __future__ import annotations

import contextlib
from collections.abc import Sequence
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from coordtool.atomic import atomic_path, remove_dead_temps
from coordtool.errors import BadResultError, CoordtoolError
from coordtool.results.sweep_layout import PARTS_DIR, SWEEP_FILE
from coordtool.sweep.rows import SCHEMA, RunStatus, SweepRow, rows_to_table

__all__ = [
    "PARTS_DIR",
    "SWEEP_FILE",
    "SweepStore",
    "finished_run_ids",
    "has_sweep_rows",
    "read_sweep_table",
]


def _read(path: Path) -> pa.Table:
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowInvalid) as err:
        raise BadResultError(f"{path}: not a readable Parquet file ({err})") from err
    missing = [name for name in SCHEMA.names if name not in table.column_names]
    if missing:
        raise BadResultError(f"{path}: not a sweep table; missing columns {', '.join(missing)}")
    return table.select(SCHEMA.names).cast(SCHEMA)


def _merge(tables: Sequence[pa.Table]) -> pa.Table:
    """One table with one set of rows per run: the rows of a run's latest table win.

    The tables are in writing order (sweep.parquet, then the parts), so a rerun of a failed
    run replaces its failed row.
    """
    if not tables:
        return SCHEMA.empty_table()
    ids = [t.column("run_id").to_pylist() for t in tables]
    latest = {rid: k for k, table_ids in enumerate(ids) for rid in table_ids}
    kept = [
        table.filter(pa.array([latest[rid] == k for rid in table_ids], pa.bool_()))
        for k, (table, table_ids) in enumerate(zip(tables, ids, strict=True))
    ]
    merged = pa.concat_tables(kept)
    order = pc.sort_indices(merged, [("run_index", "ascending"), ("controller", "ascending")])
    return merged.take(order)


def read_sweep_table(out_dir: Path) -> pa.Table:
    """Every finished row of a sweep directory (the compacted file and any leftover parts).

    Raises:
        BadResultError: the directory holds no sweep.parquet and no parts, or they are bad.
    """
    out_dir = Path(out_dir)
    path = out_dir / SWEEP_FILE
    parts = sorted((out_dir / PARTS_DIR).glob("part-*.parquet"))
    if not path.is_file() and not parts:
        raise BadResultError(f"{out_dir}: no {SWEEP_FILE}; expected a `coordtool sweep` output")
    tables = ([_read(path)] if path.is_file() else []) + [_read(p) for p in parts]
    return _merge(tables)


def has_sweep_rows(out_dir: Path) -> bool:
    """Whether a directory holds sweep rows (compacted or in parts)."""
    out_dir = Path(out_dir)
    return (out_dir / SWEEP_FILE).is_file() or any((out_dir / PARTS_DIR).glob("part-*.parquet"))


def finished_run_ids(out_dir: Path) -> frozenset[str]:
    """Ids of the runs of a sweep directory that finished ok (none if it holds no rows)."""
    if not has_sweep_rows(out_dir):
        return frozenset()
    table = read_sweep_table(out_dir)
    ok = table.filter(pc.equal(table.column("status"), RunStatus.OK.value))
    return frozenset(ok.column("run_id").to_pylist())


class SweepStore:
    """The rows of one sweep directory: append finished runs, compact, list what is done."""

    def __init__(self, out_dir: Path) -> None:
        """Open (and create) a sweep directory.

        Raises:
            CoordtoolError: the directory cannot be created.
        """
        self.out_dir = Path(out_dir)
        self.path = self.out_dir / SWEEP_FILE
        self.parts_dir = self.out_dir / PARTS_DIR
        try:
            self.out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise CoordtoolError(f"{out_dir}: cannot create it ({err.strerror})") from err
        # a killed sweep's part files, whatever their number; then each part is written
        # without a scan of the folder for its own (which grew with the parts)
        remove_dead_temps(self.parts_dir)
        existing = sorted(self.parts_dir.glob("part-*.parquet"))
        self._next = 1 + max((int(p.stem.split("-")[1]) for p in existing), default=0)

    def append(self, rows: Sequence[SweepRow]) -> None:
        """Write finished rows as one new part file (atomically: temp file, then rename).

        All rows of a run must be in one call: on reading, a run's rows in the latest
        part replace its earlier rows (a rerun of a failed run replaces its failed row).
        """
        if not rows:
            return
        path = self.parts_dir / f"part-{self._next:06d}.parquet"
        try:
            self.parts_dir.mkdir(exist_ok=True)
            with atomic_path(path, stale_removed=True) as tmp:
                pq.write_table(rows_to_table(rows), tmp)
        except OSError as err:
            raise CoordtoolError(f"{path}: cannot write sweep rows ({err})") from err
        self._next += 1

    def compact(self) -> int:
        """Merge sweep.parquet and the parts into sweep.parquet; remove the parts.

        Returns:
            The number of rows in sweep.parquet.
        """
        parts = sorted(self.parts_dir.glob("part-*.parquet"))
        if not parts and self.path.is_file():
            return pq.read_metadata(self.path).num_rows
        table = read_sweep_table(self.out_dir) if parts else SCHEMA.empty_table()
        try:
            with atomic_path(self.path) as tmp:
                pq.write_table(table, tmp)
        except OSError as err:
            raise CoordtoolError(f"{self.path}: cannot write ({err})") from err
        for part in parts:
            part.unlink(missing_ok=True)
        with contextlib.suppress(OSError):
            self.parts_dir.rmdir()
        return table.num_rows
