"""Write timeseries.parquet from controller traces, one bounded row group at a time."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from coordtool.core.trace import BLOCK_ROWS, ControllerTrace
from coordtool.results.schema import CONTROLLER_COLUMN, trace_columns

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "ROW_GROUP_ROWS",
    "TimeseriesWriter",
    "timeseries_frame",
    "timeseries_schema",
    "write_timeseries",
]

ROW_GROUP_ROWS = BLOCK_ROWS  # a streamed run's block is one row group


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

    It is taken from pandas itself on zero rows, so reading the file back with pandas gives
    the same columns and dtypes as timeseries_frame.
    """
    import pandas as pd  # for the pandas metadata of the schema, at writing time only

    empty = pd.DataFrame({CONTROLLER_COLUMN: np.full(0, trace.controller)})
    empty = empty.assign(**dict(trace_columns(trace, slice(0, 0))))
    return pa.Schema.from_pandas(empty, preserve_index=False)


def _batch(trace: ControllerTrace, rows: slice, schema: pa.Schema) -> pa.RecordBatch:
    """Rows of one trace as a record batch; float columns are wrapped, not copied, when dense."""
    k = len(range(*rows.indices(trace.steps)))
    arrays = [pa.repeat(pa.scalar(trace.controller, schema.field(0).type), k)]
    arrays += [pa.array(values) for _, values in trace_columns(trace, rows)]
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
                self.path, self._schema, compression="snappy", use_dictionary=[CONTROLLER_COLUMN]
            )
        assert self._schema is not None
        rows = self.row_group_rows
        for a in range(0, block.steps, rows):
            batch = _batch(block, slice(a, a + rows), self._schema)
            self._writer.write_batch(batch, row_group_size=rows)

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
    plain: smaller and several times faster to write than dictionaries per row group).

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
