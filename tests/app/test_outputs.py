"""One output-path policy for every command, checked before any work."""

from __future__ import annotations

from pathlib import Path

import pytest

from coordtool.app.outputs import OutKind, check_out
from coordtool.errors import BadConfigError
from tests.support.cli import assert_one_line_error, run_cli


def test_a_path_of_the_right_kind_or_a_new_one_is_accepted(tmp_path: Path) -> None:
    (tmp_path / "old.html").write_text("")
    (tmp_path / "run").mkdir()
    for path, kind in (
        (tmp_path / "old.html", OutKind.FILE),
        (tmp_path / "new" / "deeper" / "a.html", OutKind.FILE),
        (tmp_path / "run", OutKind.FOLDER),
        (tmp_path / "new" / "run", OutKind.FOLDER),
    ):
        assert check_out(path, "--out", kind, "x") == path
    assert not (tmp_path / "new").exists()  # nothing is made before the work succeeds


@pytest.mark.parametrize(
    ("make", "kind", "fragment"),
    [
        (lambda p: p.mkdir(), OutKind.FILE, "is a folder; expected a file such as x"),
        (lambda p: p.write_text(""), OutKind.FOLDER, "is a file; expected a folder such as x"),
    ],
)
def test_a_path_of_the_other_kind_is_refused(tmp_path: Path, make, kind, fragment) -> None:
    make(tmp_path / "out")
    with pytest.raises(BadConfigError, match=f"--flag {tmp_path / 'out'}: {fragment}"):
        check_out(tmp_path / "out", "--flag", kind, "x")


def test_a_file_in_the_way_of_the_folders_is_refused(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("")
    with pytest.raises(BadConfigError, match="file is a file; expected a folder"):
        check_out(tmp_path / "file" / "sub" / "run", "--out", OutKind.FOLDER, "x")


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["simulate", "--duration", "0.5", "--out", "{file}"], ["--out", "is a file"]),
        (["replay", "missing.mcap", "--out", "{file}"], ["--out", "is a file"]),
        (["report", "{folder}", "--html", "{folder}"], ["--html", "is a folder"]),
        (["report", "{folder}", "--html", "r.html", "--png", "{file}"], ["--png", "is a file"]),
        (["record", "--spacenav", "--out", "{folder}"], ["--out", "is a folder"]),
        (["sweep", "plan.toml", "--out", "{file}"], ["--out", "is a file"]),
    ],
    ids=["simulate", "replay", "report-html", "report-png", "record", "sweep"],
)
def test_every_command_checks_its_outputs_first(tmp_path: Path, args, fragments) -> None:
    (tmp_path / "file").write_text("")
    (tmp_path / "folder").mkdir()
    names = {"file": str(tmp_path / "file"), "folder": str(tmp_path / "folder")}
    proc = run_cli(*(a.format(**names) for a in args), cwd=tmp_path)
    assert_one_line_error(proc, *fragments)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "folder"]
    assert not any((tmp_path / "folder").iterdir())
