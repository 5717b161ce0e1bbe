"""Bad input to `coordtool report`: exit 1, one clear line, no half-written HTML."""

from __future__ import annotations

import json
import subprocess
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest

from coordtool.app import cli
from coordtool.errors import BadResultError
from coordtool.report import load_run

from .helpers import COORDTOOL

OLD_PAGE = "<html>an older report</html>"


def run_main(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], *args: str):
    """Run coordtool's real entry point in-process; return (exit code, stdout, stderr)."""
    monkeypatch.setattr("sys.argv", ["coordtool", *args])
    with pytest.raises(SystemExit) as exc:
        cli.main()
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def assert_one_line_error(err: str, *needles: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected one line, got:\n{err}"
    assert lines[0].startswith("error: ")
    assert "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], f"{needle!r} not in {lines[0]!r}"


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


def test_missing_metrics(monkeypatch, capsys, tmp_path, synthetic_dir):
    run = synthetic_dir("run")
    (run / "metrics.json").unlink()
    page = tmp_path / "report.html"
    page.write_text(OLD_PAGE)
    code, _, err = run_main(monkeypatch, capsys, "report", str(run), "--html", str(page))
    assert code == 1
    assert_one_line_error(err, str(run), "metrics.json")
    assert page.read_text() == OLD_PAGE
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html", "run"]


def test_unknown_schema(monkeypatch, capsys, tmp_path, synthetic_dir):
    run = edit_metrics(synthetic_dir("run"), lambda d: d.update(schema="coordtool.metrics/9"))
    page = tmp_path / "report.html"
    code, _, err = run_main(monkeypatch, capsys, "report", str(run), "--html", str(page))
    assert code == 1
    assert_one_line_error(err, "metrics.json", "coordtool.metrics/9", "coordtool.metrics/1")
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
def test_timeseries_not_matching_metrics(monkeypatch, capsys, tmp_path, synthetic_dir, case):
    edit, needles = case
    run = synthetic_dir("run", edit=edit)
    good = synthetic_dir("good")
    page = tmp_path / "report.html"
    code, _, err = run_main(monkeypatch, capsys, "report", str(good), str(run), "--html", str(page))
    assert code == 1
    assert_one_line_error(err, str(run), *needles)
    assert not page.exists()


def test_output_in_missing_folder_is_made_as_for_every_command(
    monkeypatch, capsys, tmp_path, synthetic_dir
):
    run = synthetic_dir("run")
    page = tmp_path / "no-such-folder" / "report.html"
    monkeypatch.setattr("sys.argv", ["coordtool", "report", str(run), "--html", str(page)])
    cli.main()
    assert capsys.readouterr().err == ""
    assert page.read_text().lstrip().lower().startswith("<!doctype html>")


def test_png_folder_is_a_file(monkeypatch, capsys, tmp_path, synthetic_dir):
    run = synthetic_dir("run")
    blocker = tmp_path / "figs"
    blocker.write_text("")
    page = tmp_path / "report.html"
    args = ("report", str(run), "--html", str(page), "--png", str(blocker))
    code, _, err = run_main(monkeypatch, capsys, *args)
    assert code == 1
    assert_one_line_error(err, str(blocker))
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
    cmd = [str(COORDTOOL), "report", str(tmp_path / "absent"), "--html", str(page)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 1
    assert_one_line_error(done.stderr, "absent")
    assert not page.exists()
