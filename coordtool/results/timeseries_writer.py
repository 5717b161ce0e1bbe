"""Write timeseries.parquet from controller traces, one bounded row group at a time."""

from __future__ import annotations

import importlib.metadata
import json
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from coordtool.core.trace import BLOCK_ROWS, ControllerTrace
from coordtool.results.schema import CONTROLLER_COLUMN, timeseries_columns, trace_columns

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "PAGE_BYTES",
    "PIECE_ROWS",
    "ROW_GROUP_ROWS",
    "UNCOMPRESSED_FIELDS",
    "TimeseriesWriter",
    "timeseries_frame",
    "timeseries_schema",
    "write_timeseries",
]

ROW_GROUP_ROWS = BLOCK_ROWS  # a streamed run's block is one row group

PAGE_BYTES = 96 * 1024
"""Most bytes of a column's data page (Parquet's default is 1 MiB). A row group's column
is 128 kB of doubles: in one page, its buffers (the encoded page, snappy's output) are
above the fixed mmap threshold a command sets (app.process.return_freed_memory), so each
is fresh pages from the system, a third of the file's CPU (a 600 s spaceball run's 8 row
groups of 44 columns); in pages of at most 96 kB they are heap reused."""

PIECE_ROWS = PAGE_BYTES // 8
"""Rows of a row group's piece: the copies of a 2-D field's columns (strided views) are
made a piece at a time, each below the mmap threshold for the same reason."""

UNCOMPRESSED_FIELDS = frozenset({"pose", "e_pos", "e_yaw", "e_rot", "e_contour", "u", "base", "q"})
"""Trace fields whose columns are stored uncompressed: the measured states, errors and
commands use every bit of their doubles; snappy took at most 1 % off each column of a 600 s
spaceball run (13-21 %, 20 kB, off the pose's z, roll and pitch of the straight-line run)
for its CPU. The others it shrinks by 6-95 %: the time, the reference pose (to 5 % when it
is constant), the path's s and lag, the flags."""


def timeseries_frame(traces: Sequence[ControllerTrace]) -> pd.DataFrame:
    """The rows of timeseries.parquet for these traces, as one table (a copy of every trace)."""
    import pandas as pd  # lazily: 75 MB that a simulation need not hold

    frames = []
    for trace in traces:
        data: dict[str, object] = {CONTROLLER_COLUMN: np.full(trace.steps, trace.controller)}
        data.update(trace_columns(trace))
        frames.append(pd.DataFrame(data))
    return pd.concat(frames, ignore_index=True)


def timeseries_schema(trace: ControllerTrace) -> pa.Schema:
    """The Arrow schema (with pandas' metadata) DataFrame.to_parquet gives timeseries_frame.

    With pandas >= 3 it is built here, as pyarrow builds it from pandas (pyarrow's
    pandas_compat), without importing pandas (~35 MB a simulation need not hold; a test
    checks it against pandas' own); older pandas: taken from pandas itself on zero rows.
    Either way, reading the file back with pandas gives the columns and dtypes of
    timeseries_frame.
    """
    pandas_version = importlib.metadata.version("pandas")
    if int(pandas_version.split(".")[0]) >= 3:
        return _pandas3_schema(trace, pandas_version)
    import pandas as pd  # for the pandas metadata of the schema, at writing time only

    empty = pd.DataFrame({CONTROLLER_COLUMN: np.full(0, trace.controller)})
    empty = empty.assign(**dict(trace_columns(trace, slice(0, 0))))
    return pa.Schema.from_pandas(empty, preserve_index=False)


def _pandas3_schema(trace: ControllerTrace, pandas_version: str) -> pa.Schema:
    """pa.Schema.from_pandas(timeseries_frame([trace])[:0], preserve_index=False), pandas 3."""
    fields = [pa.field(CONTROLLER_COLUMN, pa.large_string())]
    columns: list[dict[str, object]] = [
        {
            "name": CONTROLLER_COLUMN,
            "field_name": CONTROLLER_COLUMN,
            "pandas_type": "object",
            "numpy_type": "str",
            "metadata": None,
        }
    ]
    for name, values in trace_columns(trace, slice(0, 0)):
        kind = "bool" if values.dtype == np.bool_ else "float64"
        fields.append(pa.field(name, pa.bool_() if kind == "bool" else pa.float64()))
        columns.append(
            {
                "name": name,
                "field_name": name,
                "pandas_type": kind,
                "numpy_type": kind,
                "metadata": None,
            }
        )
    metadata = {
        "index_columns": [],
        "column_indexes": [],
        "columns": columns,
        "attributes": {},
        "creator": {"library": "pyarrow", "version": pa.__version__},
        "pandas_version": pandas_version,
    }
    return pa.schema(fields, metadata={b"pandas": json.dumps(metadata).encode()})


def _compression(n_joints: int) -> dict[str, str]:
    """Each column's codec (for an arm of n_joints): none for UNCOMPRESSED_FIELDS', else snappy."""
    codecs = {CONTROLLER_COLUMN: "snappy"}
    for column in timeseries_columns(n_joints):
        codecs[column.name] = "none" if column.field in UNCOMPRESSED_FIELDS else "snappy"
    return codecs


def _column(values: np.ndarray) -> pa.Array:
    """A float64 or bool column (K,) as an Arrow array without nulls, as pa.array makes it.

    Made from its buffers: pa.array imports pandas (to look for a Series), ~35 MB.
    """
    if values.dtype == np.bool_:
        bits = np.packbits(values, bitorder="little")
        return pa.Array.from_buffers(pa.bool_(), values.size, [None, pa.py_buffer(bits)])
    data = np.ascontiguousarray(values, dtype=np.float64)
    return pa.Array.from_buffers(pa.float64(), values.size, [None, pa.py_buffer(data)])


def _repeated(text: str, k: int, kind: pa.DataType) -> pa.Array:
    """(k,) the same string, as pa.repeat gives it (large_string or string)."""
    raw = text.encode()
    wide = kind == pa.large_string()
    offsets = np.arange(k + 1, dtype=np.int64 if wide else np.int32) * len(raw)
    buffers = [None, pa.py_buffer(offsets), pa.py_buffer(raw * k)]
    return pa.Array.from_buffers(kind, k, buffers)


def _batch(trace: ControllerTrace, rows: slice, schema: pa.Schema) -> pa.RecordBatch:
    """Rows of one trace as a record batch; float columns are wrapped, not copied, when dense."""
    k = len(range(*rows.indices(trace.steps)))
    arrays = [_repeated(trace.controller, k, schema.field(0).type)]
    arrays += [_column(values) for _, values in trace_columns(trace, rows)]
    return pa.RecordBatch.from_arrays(arrays, schema=schema)


class TimeseriesWriter:
    """timeseries.parquet written block by block: each block's rows as row groups.

    Blocks come controller after controller, each controller's in order; a block is cut
    into row groups of row_group_rows rows from its first row, so blocks of exactly
    row_group_rows rows (core.trace.BLOCK_ROWS) give the row groups write_timeseries
    gives the whole traces: the same file, byte for byte.
    """

    def __init__(self, path: Path, row_group_rows: int = ROW_GROUP_ROWS) -> None:
        self.path, self.row_group_rows = path, row_group_rows
        self._writer: pq.ParquetWriter | None = None
        self._schema: pa.Schema | None = None

    def write(self, block: ControllerTrace) -> None:
        """Append the rows of block (views are not kept).

        Raises:
            OSError: the file cannot be written.
        """
        if self._writer is None:
            self._schema = timeseries_schema(block)
            # Dictionaries only where values repeat: on float columns they cost time and space.
            self._writer = pq.ParquetWriter(
                self.path,
                self._schema,
                compression=_compression(block.q.shape[1]),
                use_dictionary=[CONTROLLER_COLUMN],
                data_page_size=PAGE_BYTES,
            )
        assert self._schema is not None
        rows = self.row_group_rows
        for a in range(0, block.steps, rows):
            b = min(a + rows, block.steps)
            pieces = [
                _batch(block, slice(p, min(p + PIECE_ROWS, b)), self._schema)
                for p in range(a, b, PIECE_ROWS)
            ]
            table = pa.Table.from_batches(pieces, schema=self._schema)
            self._writer.write_table(table, row_group_size=rows)

    def close(self) -> None:
        """Write the footer (nothing if no row was written)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None


def write_timeseries(
    path: Path, traces: Sequence[ControllerTrace], row_group_rows: int = ROW_GROUP_ROWS
) -> None:
    """Write every trace's rows, controller after controller, as timeseries.parquet.

    Read back, it is the table ``timeseries_frame(traces).to_parquet(path, index=False)``
    wrote (same schema and pandas metadata), but no whole-run table is ever built: each
    row group holds at most row_group_rows rows of one controller, made from views of the
    trace's arrays. Only "controller" is dictionary-encoded (the floats are
    plain: smaller and several times faster to write than dictionaries per row group);
    UNCOMPRESSED_FIELDS' columns are not compressed, the others with snappy; pages of at most
    PAGE_BYTES.

    Args:
        path: the file to write.
        traces: the controllers, in file order; all with the same number of arm joints.
        row_group_rows: rows per Parquet row group (and per batch held in memory).

    Raises:
        OSError: the file cannot be written.
    """
    writer = TimeseriesWriter(path, row_group_rows)
    try:
        for trace in traces:
            writer.write(trace)
    finally:
        writer.close()
