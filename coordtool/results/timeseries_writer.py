"""Write timeseries.parquet from controller traces, one bounded row group at a time."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from coordtool.core.trace import ControllerTrace
from coordtool.results.schema import CONTROLLER_COLUMN, trace_columns

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["ROW_GROUP_ROWS", "timeseries_frame", "timeseries_schema", "write_timeseries"]

ROW_GROUP_ROWS = 16_384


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
    schema = timeseries_schema(traces[0])
    # Dictionaries only where values repeat: on float columns they cost time and space.
    dictionary = [CONTROLLER_COLUMN]
    with pq.ParquetWriter(path, schema, compression="snappy", use_dictionary=dictionary) as writer:
        for trace in traces:
            for a in range(0, trace.steps, row_group_rows):
                batch = _batch(trace, slice(a, a + row_group_rows), schema)
                writer.write_batch(batch, row_group_size=row_group_rows)
