"""Atomic writes: the whole new content or the old, no temporary left behind."""

from __future__ import annotations

import os
import stat
import subprocess
from pathlib import Path

import pytest

from coordtool.atomic import (
    atomic_dir,
    atomic_open,
    atomic_path,
    remove_dead_temps,
    temp_sibling,
    write_atomic,
)


class BoomError(Exception):
    pass


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_write_atomic_replaces_the_file_with_a_plain_files_mode(tmp_path):
    path = tmp_path / "a.bin"
    path.write_bytes(b"old")
    old = os.umask(0o027)
    try:
        write_atomic(path, b"new")
    finally:
        os.umask(old)
    assert path.read_bytes() == b"new"
    assert _mode(path) == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bin"]


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "a.bin"
    path.write_bytes(b"old")
    with pytest.raises(BoomError), atomic_open(path) as fh:
        fh.write(b"half")
        raise BoomError
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.bin"]


def test_atomic_path_hands_a_hidden_sibling_and_renames_it(tmp_path):
    path = tmp_path / "part-000001.parquet"
    with atomic_path(path) as tmp:
        assert tmp.parent == tmp_path
        assert tmp.name.startswith(".part-000001.parquet.") and tmp.suffix == ".tmp"
        assert not list(tmp_path.glob("part-*.parquet"))
        tmp.write_text("rows")
    assert path.read_text() == "rows"
    assert not tmp.exists()


def test_missing_folders_are_made_and_a_file_in_the_way_is_an_oserror(tmp_path):
    write_atomic(tmp_path / "new" / "deeper" / "a.bin", b"x")
    assert (tmp_path / "new" / "deeper" / "a.bin").read_bytes() == b"x"
    (tmp_path / "file").write_text("")
    with pytest.raises(FileExistsError):
        write_atomic(tmp_path / "file" / "a.bin", b"x")


def test_temp_sibling_folder_is_not_private(tmp_path):
    old = os.umask(0o022)
    try:
        folder = temp_sibling(tmp_path / "out", directory=True)
    finally:
        os.umask(old)
    assert folder.is_dir() and _mode(folder) == 0o755


def test_atomic_dir_makes_a_new_folder_whole(tmp_path):
    out = tmp_path / "out"
    with atomic_dir(out) as tmp:
        assert not out.exists()
        (tmp / "a.json").write_text("a")
        (tmp / "b.parquet").write_text("b")
    assert sorted(p.name for p in out.iterdir()) == ["a.json", "b.parquet"]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_atomic_dir_over_a_folder_replaces_what_it_wrote_and_keeps_the_rest(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "a.json").write_text("old")
    (out / "notes.txt").write_text("mine")
    with atomic_dir(out) as tmp:
        (tmp / "a.json").write_text("new")
    assert (out / "a.json").read_text() == "new"
    assert (out / "notes.txt").read_text() == "mine"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_a_failed_atomic_dir_leaves_nothing(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(BoomError), atomic_dir(out) as tmp:
        (tmp / "a.json").write_text("half")
        raise BoomError
    assert not list(tmp_path.iterdir())


def test_a_killed_writers_file_is_removed_by_the_next_write(tmp_path):
    """report --html or robot init killed mid-write leave .<name>.<pid>.<random>.tmp."""
    dead = subprocess.Popen(["true"])
    dead.wait()
    target = tmp_path / "report.html"
    stale = tmp_path / f".report.html.{dead.pid}.k1ll3d_x.tmp"
    live = tmp_path / f".report.html.{os.getppid()}.w0rk1ng_.tmp"  # a running writer's
    other = tmp_path / f".report.html.5.{dead.pid}.x.tmp"  # the file 'report.html.5''s
    for path in (stale, live, other):
        path.write_text("half")
    write_atomic(target, b"whole")
    assert target.read_bytes() == b"whole"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [target.name, live.name, other.name]
    )


def test_every_dead_writers_temporary_of_a_folder_goes_with_one_scan(tmp_path):
    """remove_dead_temps: remove_stale of every name in the folder, nothing else."""
    dead = subprocess.Popen(["true"])
    dead.wait()
    gone = [
        tmp_path / f".part-000047.parquet.{dead.pid}.k1ll3d_x.tmp",
        tmp_path / f".part-000002.parquet.{dead.pid}.abc.tmp",
        tmp_path / f".report.html.5.{dead.pid}.x.tmp",  # the file 'report.html.5''s
    ]
    kept = [
        tmp_path / f".part-000003.parquet.{os.getppid()}.w0rk1ng_.tmp",  # a running writer's
        tmp_path / f".notes.{dead.pid}.tmp",  # no random part: not a temporary's name
        tmp_path / f"part.{dead.pid}.x.tmp",  # not hidden
        tmp_path / "part-000001.parquet",
    ]
    for path in (*gone, *kept):
        path.write_text("half")
    folder = tmp_path / f".run.{dead.pid}.abc123.tmp"  # a temporary folder
    (folder / "sub").mkdir(parents=True)
    assert sorted(remove_dead_temps(tmp_path)) == sorted([*gone, folder])
    assert sorted(tmp_path.iterdir()) == sorted(kept)
    assert remove_dead_temps(tmp_path / "missing") == []
