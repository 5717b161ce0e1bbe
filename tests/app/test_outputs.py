"""One output-path policy for every command, checked before any work."""

from __future__ import annotations

from pathlib import Path

import pytest

from coordtool.app.outputs import OutKind, check_out, made_parents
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


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["simulate", "--scenario", "nope", "--out", "{out}"], ["--scenario", "nope"]),
        (["replay", "{log}", "--out", "{out}"], ["bad.mcap"]),
        (["report", "missing", "--html", "{out}/r.html", "--png", "{out}/png"], ["missing"]),
        (["record", "--spacenav", "--socket", "no.sock", "--out", "{out}/s.mcap"], ["no.sock"]),
        (["sweep", "missing.toml", "--out", "{out}"], ["missing.toml"]),
    ],
    ids=["simulate", "replay", "report", "record", "sweep"],
)
def test_a_failed_command_leaves_no_folder_it_made(tmp_path: Path, args, fragments) -> None:
    (tmp_path / "kept").mkdir()  # an empty folder that was there: not the command's to remove
    (tmp_path / "bad.mcap").write_bytes(b"not an mcap file")
    names = {"out": str(tmp_path / "kept" / "new" / "deeper" / "run"), "log": "bad.mcap"}
    proc = run_cli(*(a.format(**names) for a in args), cwd=tmp_path)
    assert_one_line_error(proc, *fragments)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.mcap", "kept"]
    assert not any((tmp_path / "kept").iterdir())


def test_made_folders_stay_on_success_or_when_another_process_wrote_in_them(
    tmp_path: Path,
) -> None:
    out = tmp_path / "a" / "b" / "run"
    with made_parents(out, "--out"):
        assert (tmp_path / "a" / "b").is_dir()
    assert (tmp_path / "a" / "b").is_dir()
    out = tmp_path / "c" / "d" / "run"
    with pytest.raises(RuntimeError), made_parents(out, "--out"):
        (tmp_path / "c" / "theirs").write_text("")  # another process's file, meanwhile
        raise RuntimeError
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == ["theirs"]  # d went, c stays


def test_a_folder_that_cannot_be_made_is_one_error() -> None:
    out = Path("/proc/coordtool-none/deeper/run")  # /proc takes no new folder, even from root
    line = (
        r"^--out /proc/coordtool-none/deeper/run: cannot make folder /proc/coordtool-none "
        r"\(No such file or directory\)$"
    )
    with pytest.raises(BadConfigError, match=line), made_parents(out, "--out"):
        raise AssertionError("not reached")
