"""The one schema of the result directory: its columns follow the trace, both ways."""

from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from coordtool.core.trace import ROW, ROW_FIELDS, ROW_WIDTH, ControllerTrace, TraceRecorder
from coordtool.results.directory import run, write_result_dir
from coordtool.results.load import load_run
from coordtool.results.model import ControllerSeries
from coordtool.results.schema import (
    METRICS_FILE,
    TIMESERIES_FILE,
    MetricsKey,
    column_names,
    field_arrays,
    timeseries_columns,
    trace_columns,
)
from coordtool.scenarios import build_inputs, load_scenario

N_JOINTS = 3


def _trace(steps: int = 5) -> ControllerTrace:
    """A trace whose every number tells where it came from (step k, column c: 100 k + c)."""
    rng = np.random.default_rng(0)
    rec = TraceRecorder(2, N_JOINTS)  # grows
    for k in range(steps):
        rec.next_row()[:] = 100 * k + np.arange(ROW_WIDTH)
        rec.record(
            u=100 * k + 50 + np.arange(2 + N_JOINTS),
            base=100 * k + 70 + np.arange(3),
            q=100 * k + 80 + np.arange(N_JOINTS),
            blocked_base=bool(k % 2),
            blocked_arm=bool(rng.integers(2)),
            progress=0.1 * k,
        )
    return rec.finish("traditional", None)


def test_the_row_layout_covers_the_row_once():
    covered = np.concatenate([np.arange(ROW_WIDTH)[at].reshape(-1) for _, at in ROW_FIELDS])
    assert sorted(covered.tolist()) == list(range(ROW_WIDTH))


def test_the_kernel_fills_the_row_as_row_fields_say():
    T = np.eye(4)
    T[:3, 3] = (1.0, 2.0, 3.0)
    rec = TraceRecorder(1, N_JOINTS)
    row = rec.record_pose(
        7.5, T, np.array([1.0, 2.0, 5.0]), np.eye(3), 0.1, 0.2, 0.3, 0.4, 0.5, 0.6
    )
    assert row[ROW["t_s"]] == 7.5
    np.testing.assert_array_equal(row[ROW["pose"]][:3], [1.0, 2.0, 3.0])
    assert row[ROW["e_pos"]] == pytest.approx(2.0)  # |p_ref - p| = |(0, 0, 2)|
    named = ("e_contour", "lag", "s_d", "s_star", "s_a", "s_b")
    assert [row[ROW[n]] for n in named] == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]


def test_columns_are_views_of_the_right_trace_arrays():
    trace = _trace()
    cols = dict(trace_columns(trace))
    assert list(cols) == column_names(N_JOINTS)[1:]
    np.testing.assert_array_equal(cols["t"], trace.t_s)
    np.testing.assert_array_equal(cols["roll"], trace.pose[:, 3])
    np.testing.assert_array_equal(cols["yaw_d"], trace.pose_ref[:, 5])
    np.testing.assert_array_equal(cols["s_star"], trace.s_star)
    np.testing.assert_array_equal(cols["u_r"], trace.u[:, 1])
    np.testing.assert_array_equal(cols[f"u_{N_JOINTS}"], trace.u[:, 1 + N_JOINTS])
    np.testing.assert_array_equal(cols["base_theta"], trace.base[:, 2])
    np.testing.assert_array_equal(cols["q_1"], trace.q[:, 0])
    np.testing.assert_array_equal(cols["blocked_base"], trace.blocked_base)
    # from the recorder's rows: step k, row column c holds 100 k + c
    np.testing.assert_array_equal(cols["e_rot"], 100 * np.arange(5) + 15)
    assert np.shares_memory(cols["x"], trace.pose)


def test_field_arrays_rebuild_the_trace_from_its_columns():
    trace = _trace()
    columns = timeseries_columns(N_JOINTS)
    arrays = field_arrays(columns, [values for _, values in trace_columns(trace)])
    assert set(arrays) == {c.field for c in columns}
    for name, values in arrays.items():
        np.testing.assert_array_equal(values, getattr(trace, name))


def test_series_and_trace_hold_every_field_of_the_schema():
    schema_fields = {c.field for c in timeseries_columns(N_JOINTS)}
    series_fields = {f.name for f in fields(ControllerSeries)} - {"name"}
    assert series_fields == schema_fields
    assert schema_fields <= {f.name for f in fields(ControllerTrace)}


def test_a_result_directory_reads_back_as_written(tmp_path: Path, robot):
    scenario = load_scenario("straight-line")
    inputs = build_inputs(scenario, robot, duration_s=1.0)
    result = run(robot, scenario.plant, scenario.controller, inputs)
    write_result_dir(result, tmp_path / "run")
    doc = json.loads((tmp_path / "run" / METRICS_FILE).read_text())
    assert list(doc) == [k.value for k in MetricsKey]
    assert pq.read_schema(tmp_path / "run" / TIMESERIES_FILE).names == column_names(robot.n_joints)
    loaded = load_run(tmp_path / "run")
    assert loaded.controllers == tuple(tr.controller for tr in result.traces)
    for trace in result.traces:
        series = loaded.series_of(trace.controller)
        assert series is not None
        for column in timeseries_columns(robot.n_joints):
            np.testing.assert_array_equal(column.values(series), column.values(trace))
