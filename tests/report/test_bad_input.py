"""Bad input to `coordtool report`: exit 1, one clear line, no half-written HTML."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest

from coordtool.errors import BadResultError
from coordtool.report import load_run
from tests.support.cli import assert_one_line_error, run_cli

OLD_PAGE = "<html>an older report</html>"


def edit_metrics(directory: Path, change: Callable[[dict], None]) -> Path:
    path = directory / "metrics.json"
    doc = json.loads(path.read_text())
    change(doc)
    path.write_text(json.dumps(doc))
    return directory


def drop_last_row(frames: dict[str, pd.DataFrame]) -> None:
    frames["perceptive"] = frames["perceptive"].iloc[:-1]


def rename_controller(frames: dict[str, pd.DataFrame]) -> None:
    frames["perceptive"] = frames["perceptive"].assign(controller="coordinated")


def drop_column(frames: dict[str, pd.DataFrame]) -> None:
    for name, frame in list(frames.items()):
        frames[name] = frame.drop(columns=["e_yaw"])


def test_missing_metrics(tmp_path, synthetic_dir):
    run = synthetic_dir("run")
    (run / "metrics.json").unlink()
    page = tmp_path / "report.html"
    page.write_text(OLD_PAGE)
    result = run_cli("report", str(run), "--html", str(page), in_process=True)
    assert_one_line_error(result, str(run), "metrics.json")
    assert page.read_text() == OLD_PAGE
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html", "run"]


def test_unknown_schema(tmp_path, synthetic_dir):
    run = edit_metrics(synthetic_dir("run"), lambda d: d.update(schema="coordtool.metrics/9"))
    page = tmp_path / "report.html"
    result = run_cli("report", str(run), "--html", str(page), in_process=True)
    assert_one_line_error(result, "metrics.json", "coordtool.metrics/9", "coordtool.metrics/1")
    assert not page.exists()


@pytest.mark.parametrize(
    "case",
    [
        (drop_last_row, ("timeseries.parquet", "'perceptive'", "rows", "steps")),
        (rename_controller, ("timeseries.parquet", "coordinated", "do not match")),
        (drop_column, ("timeseries.parquet", "e_yaw")),
    ],
    ids=["row-count", "controllers", "column"],
)
def test_timeseries_not_matching_metrics(tmp_path, synthetic_dir, case):
    edit, needles = case
    run = synthetic_dir("run", edit=edit)
    good = synthetic_dir("good")
    page = tmp_path / "report.html"
    result = run_cli("report", str(good), str(run), "--html", str(page), in_process=True)
    assert_one_line_error(result, str(run), *needles)
    assert not page.exists()


def test_output_in_missing_folder_is_made_as_for_every_command(tmp_path, synthetic_dir):
    run = synthetic_dir("run")
    page = tmp_path / "no-such-folder" / "report.html"
    result = run_cli("report", run, "--html", page, in_process=True)
    assert result.returncode == 0 and result.stderr == ""
    assert page.read_text().lstrip().lower().startswith("<!doctype html>")


def test_png_folder_is_a_file(tmp_path, synthetic_dir):
    run = synthetic_dir("run")
    blocker = tmp_path / "figs"
    blocker.write_text("")
    page = tmp_path / "report.html"
    args = ("report", str(run), "--html", str(page), "--png", str(blocker))
    result = run_cli(*args, in_process=True)
    assert_one_line_error(result, str(blocker))
    assert not page.exists()


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        (lambda d: d.pop("controllers"), "'controllers'"),
        (lambda d: d["controllers"]["traditional"].update(pos_rms_m="big"), "pos_rms_m"),
        (lambda d: d.update(window_s=[0.0]), "window_s"),
        (lambda d: d["robot"].pop("joint_velocity_limit_rad_s"), "joint_velocity_limit_rad_s"),
    ],
    ids=["no-controllers", "non-numeric", "window", "robot-limits"],
)
def test_malformed_metrics_name_the_key(synthetic_dir, change, needle):
    run = edit_metrics(synthetic_dir("run"), change)
    with pytest.raises(BadResultError, match=needle) as exc:
        load_run(run)
    assert "metrics.json" in str(exc.value)
    assert "\n" not in str(exc.value)


def test_not_json(synthetic_dir):
    run = synthetic_dir("run")
    (run / "metrics.json").write_text("{not json")
    with pytest.raises(BadResultError, match=r"metrics\.json: not readable JSON"):
        load_run(run)


def test_missing_or_corrupt_timeseries(synthetic_dir):
    run = synthetic_dir("run")
    (run / "timeseries.parquet").write_bytes(b"PAR1 garbage")
    with pytest.raises(BadResultError, match=r"timeseries\.parquet: not a readable Parquet"):
        load_run(run)
    (run / "timeseries.parquet").unlink()
    with pytest.raises(BadResultError, match=r"no timeseries\.parquet"):
        load_run(run)


def test_real_process_exits_1_with_one_line(tmp_path):
    """The installed console script, not only main(): exit 1 and a single stderr line."""
    page = tmp_path / "report.html"
    result = run_cli("report", tmp_path / "absent", "--html", page, timeout=120)
    assert_one_line_error(result, "absent")
    assert not page.exists()
