"""write_timeseries: the file DataFrame.to_parquet wrote, in row groups of one controller."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import coordtool.results.timeseries_writer as writer_module
from coordtool.core.loop import run_controller
from coordtool.core.trace import ControllerTrace, TraceRecorder
from coordtool.results.schema import CONTROLLER_COLUMN, timeseries_columns, trace_columns
from coordtool.results.timeseries_writer import (
    UNCOMPRESSED_FIELDS,
    timeseries_frame,
    timeseries_schema,
    write_timeseries,
)
from coordtool.scenarios import build_inputs, load_scenario


def _trace(name: str, steps: int, n_joints: int, seed: int) -> ControllerTrace:
    """A trace as the loop makes it (TraceRecorder.finish: columns are views of buffers)."""
    rng = np.random.default_rng(seed)
    rec = TraceRecorder(steps, n_joints)
    rec.f[:] = rng.standard_normal((steps, 22))
    rec.f[:, 0] = np.arange(steps) / 100.0
    rec.f[: steps // 3, 19:22] = np.nan  # perceptive references unused at first
    rec.u[:] = rng.standard_normal((steps, 2 + n_joints))
    rec.base[:] = rng.standard_normal((steps, 3))
    rec.q[:] = rng.standard_normal((steps, n_joints))
    rec.blocked[:] = rng.random((steps, 2)) > 0.7
    rec.progress[:] = 0.0
    rec.n = steps
    return rec.finish(name, None)


@pytest.mark.parametrize(("n_joints", "piece_rows"), [(7, 12_288), (6, 12_288), (7, 300)])
def test_same_table_as_the_concatenated_frames(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, n_joints: int, piece_rows: int
) -> None:
    """The same table read back, in the same row groups, however a row group's rows are
    cut into pieces (300: several a row group)."""
    monkeypatch.setattr(writer_module, "PIECE_ROWS", piece_rows)
    traces = [
        _trace("traditional", 2500, n_joints, 0),
        _trace("perceptive", 1700, n_joints, 1),
        _trace("recorded", 1, n_joints, 2),
    ]
    expected = timeseries_frame(traces)
    expected.to_parquet(tmp_path / "frame.parquet", index=False)  # the file as it used to be
    write_timeseries(tmp_path / "new.parquet", traces, row_group_rows=1000)
    got = pd.read_parquet(tmp_path / "new.parquet")
    pd.testing.assert_frame_equal(got, expected)
    pd.testing.assert_frame_equal(got, pd.read_parquet(tmp_path / "frame.parquet"))
    new, old = pq.ParquetFile(tmp_path / "new.parquet"), pq.ParquetFile(tmp_path / "frame.parquet")
    assert new.schema_arrow.equals(old.schema_arrow, check_metadata=True)
    groups = [new.metadata.row_group(i).num_rows for i in range(new.metadata.num_row_groups)]
    assert groups == [1000, 1000, 500, 1000, 700, 1]  # bounded, never across controllers


def test_columns_compressed_where_snappy_pays(tmp_path: Path) -> None:
    traces = [_trace("traditional", 2500, 7, 0), _trace("perceptive", 1700, 7, 1)]
    write_timeseries(tmp_path / "t.parquet", traces, row_group_rows=1000)
    meta = pq.ParquetFile(tmp_path / "t.parquet").metadata
    fields = {c.name: c.field for c in timeseries_columns(7)}
    uncompressed = [name for name, field in fields.items() if field in UNCOMPRESSED_FIELDS]
    assert {"x", "e_pos", "u_l", "base_theta", "q_7"} <= set(uncompressed)
    assert {"t", "x_d", "lag", "s_star", "blocked_arm"}.isdisjoint(uncompressed)
    for g in range(meta.num_row_groups):
        for j in range(meta.num_columns):
            chunk = meta.row_group(g).column(j)
            expected = "UNCOMPRESSED" if chunk.path_in_schema in uncompressed else "SNAPPY"
            assert chunk.compression == expected, chunk.path_in_schema


def test_unwritable_path_raises_oserror(tmp_path: Path) -> None:
    with pytest.raises(OSError):
        write_timeseries(tmp_path / "missing" / "t.parquet", [_trace("traditional", 10, 7, 0)])


def test_schema_is_pandas_own(robot) -> None:
    """The schema built without pandas is the one pyarrow takes from pandas on zero rows."""
    scenario = load_scenario("spaceball")
    inputs = build_inputs(scenario, robot, duration_s=0.2)
    trace = run_controller("perceptive", robot, scenario.plant, scenario.controller, inputs)
    empty = pd.DataFrame({CONTROLLER_COLUMN: np.full(0, trace.controller)})
    empty = empty.assign(**dict(trace_columns(trace, slice(0, 0))))
    expected = pa.Schema.from_pandas(empty, preserve_index=False)
    got = timeseries_schema(trace)
    assert got.equals(expected, check_metadata=True)
