"""Faults while writing results: SIGKILL, SIGINT, two writers, full and unwritable disks."""

from __future__ import annotations

import json
import os
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from coordtool import atomic
from coordtool.atomic import atomic_dir, folder_lock
from tests.support.cli import COORDTOOL, assert_one_line_error, run_cli, start_cli

RUN = ("simulate", "--duration", "3")


def _hidden(parent: Path, name: str) -> list[Path]:
    return sorted(parent.glob(f".{name}.*.tmp"))


def _wait_for(predicate, proc: subprocess.Popen[str], timeout_s: float = 120.0) -> None:
    end = time.monotonic() + timeout_s
    while not predicate():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, "timed out"
        time.sleep(0.002)


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _writing_started(parent: Path, name: str) -> bool:
    return any(any(d.iterdir()) for d in _hidden(parent, name) if d.is_dir())


@pytest.fixture(scope="module")
def old_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("old") / "run"
    assert run_cli(*RUN, "--seed", "1", "--out", out).returncode == 0
    return out


def _signal_while_writing(
    tmp_path: Path, old_run: Path, signum: int
) -> tuple[Path, dict[str, bytes], subprocess.Popen[str]]:
    """A copy of an old result, a run over it signalled once its new files are being written."""
    out = tmp_path / "run"
    shutil.copytree(old_run, out)
    before = _files(out)
    proc = start_cli(*RUN, "--seed", "2", "--out", out)
    _wait_for(lambda: _writing_started(tmp_path, "run"), proc)
    proc.send_signal(signum)
    return out, before, proc


def test_sigkill_while_writing_keeps_the_old_result_and_the_next_run_cleans_up(
    tmp_path: Path, old_run: Path
) -> None:
    out, before, proc = _signal_while_writing(tmp_path, old_run, signal.SIGKILL)
    proc.communicate()
    assert _files(out) == before  # the old result, whole: nothing of the killed run
    assert _hidden(tmp_path, "run"), "the killed run's temporary folder is the test's premise"
    again = run_cli(*RUN, "--seed", "3", "--out", out)
    assert again.returncode == 0, again.stderr
    assert _hidden(tmp_path, "run") == []  # the dead writer's folder was removed
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no lock file either
    assert json.loads((out / "metrics.json").read_text())["seed"] == 3


def test_sigint_while_writing_exits_130_and_leaves_the_old_result(
    tmp_path: Path, old_run: Path
) -> None:
    out, before, proc = _signal_while_writing(tmp_path, old_run, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert_one_line_error(err, "interrupted")
    assert _files(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_second_writer_of_one_out_fails_at_once_with_one_line(tmp_path: Path) -> None:
    out = tmp_path / "run"
    first = start_cli("simulate", "--scenario", "spaceball", "--duration", "900", "--out", out)
    _wait_for((tmp_path / ".run.lock").exists, first)
    second = run_cli(*RUN, "--out", out)
    assert first.poll() is None, "the first must still be running for the test to mean anything"
    assert_one_line_error(second, f"--out {out}", "another coordtool process", str(first.pid))
    first.send_signal(signal.SIGINT)  # Ctrl-C while simulating: nothing written, lock gone
    _, err = first.communicate(timeout=120)
    assert first.returncode == 130, err
    assert list(tmp_path.iterdir()) == []


def test_replacing_swaps_the_whole_folder_and_keeps_the_users_files(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    for name, text in (
        ("metrics.json", "old"),
        ("timeseries.parquet", "old"),
        ("notes.txt", "mine"),
    ):
        (out / name).write_text(text)
    (out / "plots").mkdir()
    (out / "plots" / "a.png").write_text("png")
    with atomic_dir(out) as tmp:
        (tmp / "metrics.json").write_text("new")
        (tmp / "timeseries.parquet").write_text("new")
        assert (out / "metrics.json").read_text() == "old"  # nothing moves before the end
    assert {p.name: p.read_text() for p in out.iterdir() if p.is_file()} == {
        "metrics.json": "new",
        "timeseries.parquet": "new",
        "notes.txt": "mine",
    }
    assert (out / "plots" / "a.png").read_text() == "png"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_the_exchange_is_one_renameat2_and_the_fallback_two_renames(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "f").write_text("a")
    (b / "f").write_text("b")
    assert atomic.exchange(a, b)  # this machine's kernel and file system have it
    assert (a / "f").read_text() == "b" and (b / "f").read_text() == "a"
    monkeypatch.setattr(atomic, "_LIBC", None)  # a kernel without renameat2
    assert not atomic.exchange(a, b)
    out = tmp_path / "run"
    out.mkdir()
    (out / "metrics.json").write_text("old")
    with atomic_dir(out) as tmp:
        (tmp / "metrics.json").write_text("new")
    assert (out / "metrics.json").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b", "run"]


def test_the_lock_refuses_another_process_and_stale_folders_of_live_pids_stay(
    tmp_path: Path,
) -> None:
    out = tmp_path / "run"
    dead = subprocess.Popen(["true"])
    dead.wait()
    stale = tmp_path / f".run.{dead.pid}.abc123.tmp"
    live = tmp_path / f".run.{os.getppid()}.def456.tmp"  # a running process: not ours to remove
    for folder in (stale, live):
        folder.mkdir()
        (folder / "metrics.json").write_text("half")
    with folder_lock(out):
        assert not stale.exists() and live.exists()
        code = (
            "import sys; from coordtool.atomic import folder_lock, FolderBusyError\n"
            "try:\n"
            f"    with folder_lock({str(out)!r}): sys.exit(0)\n"
            "except FolderBusyError as err: print(err.strerror); sys.exit(3)\n"
        )
        other = subprocess.run(
            [sys.executable, "-c", code], check=False, capture_output=True, text=True, timeout=60
        )
        assert other.returncode == 3 and f"pid {os.getpid()}" in other.stdout, other
        with folder_lock(out):  # re-entrant within the process
            pass
    assert sorted(p.name for p in tmp_path.iterdir()) == [live.name]  # lock file removed


def _full_disk(size: int = 200_000) -> None:
    """In the child: writing a file beyond size bytes fails with EFBIG (a full disk)."""
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))


def test_a_full_disk_is_one_line_and_leaves_nothing(tmp_path: Path, old_run: Path) -> None:
    from tests.support.cli import _env

    for existing in (False, True):
        out = tmp_path / f"run{existing}"
        if existing:
            shutil.copytree(old_run, out)
        before = _files(out) if existing else None
        proc = subprocess.run(
            [str(COORDTOOL), "simulate", "--scenario", "spaceball", "--out", str(out)],
            check=False,
            capture_output=True,
            text=True,
            env=_env(None),
            preexec_fn=_full_disk,
            timeout=300,
        )
        assert_one_line_error(proc.stderr, str(out), "cannot write")
        assert proc.returncode == 1
        assert (_files(out) if existing else out.exists()) == (before if existing else False)
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
            f"run{e}" for e in (True,) if e and existing
        )


@pytest.mark.parametrize(
    ("out", "fragment"),
    [
        ("/proc/coordtool-run", "not writable"),
        ("/proc/self/coordtool-run", "not writable"),
        ("x" * 300, "a name of 300 bytes"),
        ("", "expected a folder name"),
        (".", "expected a folder name"),
    ],
)
def test_an_unusable_out_is_refused_before_the_run(tmp_path: Path, out: str, fragment: str) -> None:
    result = run_cli(*RUN, "--out", out, cwd=tmp_path, in_process=True)
    assert_one_line_error(result, "--out", fragment)
    assert list(tmp_path.iterdir()) == []


def test_report_refuses_to_write_over_its_input(tmp_path: Path, old_run: Path) -> None:
    run = tmp_path / "run"
    shutil.copytree(old_run, run)
    before = _files(run)
    for target in ("metrics.json", "timeseries.parquet", "log.mcap"):
        result = run_cli("report", run, "--html", run / target, in_process=True)
        assert_one_line_error(result, f"--html {run / target}", "input")
    assert run_cli("report", run, "--html", "", in_process=True).returncode == 1
    for flags in (("--html", "/proc/r.html"), ("--html", tmp_path / "r.html", "--png", "/proc/f")):
        result = run_cli("report", run, *flags, in_process=True)
        assert_one_line_error(result, "not writable")
    assert not (tmp_path / "r.html").exists()
    assert _files(run) == before


SMALL_SWEEP = """# two short runs: one of a good scenario, one of a scenario whose runs fail
scenario = ["straight-line", "bad-q.toml"]
[fixed]
duration_s = 1.0
rate_hz = 50.0
"""


def test_a_sweep_with_failed_runs_exits_1_saying_how_many(tmp_path: Path) -> None:
    from tests.sweep.sweep_helpers import BAD_Q_SCENARIO

    (tmp_path / "bad-q.toml").write_text(BAD_Q_SCENARIO)
    (tmp_path / "plan.toml").write_text(SMALL_SWEEP)
    out = tmp_path / "sweep"
    result = run_cli("sweep", tmp_path / "plan.toml", "--workers", "1", "--out", out)
    assert_one_line_error(result, "1 of 2 runs failed", str(out / "sweep.parquet"))
    assert "2 runs: 0 already done, 2 run, 1 failed" in result.stdout
    assert (out / "sweep.parquet").is_file()


def test_a_sweep_into_a_full_disk_leaves_no_temporary_file(tmp_path: Path) -> None:
    from tests.support.cli import _env

    (tmp_path / "plan.toml").write_text(SMALL_SWEEP.replace(', "bad-q.toml"', ""))
    out = tmp_path / "sweep"
    proc = subprocess.run(
        [str(COORDTOOL), "sweep", str(tmp_path / "plan.toml"), "--workers", "1", "--out", str(out)],
        check=False,
        capture_output=True,
        text=True,
        env=_env(None),
        preexec_fn=lambda: _full_disk(100),
        timeout=300,
    )
    assert_one_line_error(proc.stderr, str(out), "cannot write")
    assert proc.returncode == 1
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == [tmp_path / "plan.toml"]


def _in_private_tmpfs(
    folder: Path, size_kb: int, script: str, options: str = ""
) -> subprocess.CompletedProcess[str]:
    """Run a shell script with a tmpfs of size_kb mounted on folder, in a user and mount
    namespace of its own: a real full (or read-only) disk that no other process sees."""
    mount = f'mount -t tmpfs -o size={size_kb}k{options} tmpfs "{folder}" && {script}'
    return subprocess.run(
        ["unshare", "--user", "--map-root-user", "--mount", "sh", "-c", mount],
        check=False,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_a_really_full_disk_is_one_line_and_keeps_the_old_result(
    tmp_path: Path, old_run: Path
) -> None:
    disk = tmp_path / "disk"
    disk.mkdir()
    probe = _in_private_tmpfs(disk, 64, "true")
    assert probe.returncode == 0, f"the test needs unshare --user --mount: {probe.stderr}"
    size_kb = sum(p.stat().st_size for p in old_run.iterdir()) // 1024 + 96
    out = disk / "run"
    script = (
        f'cp -r "{old_run}" "{out}" && sha256sum "{out}"/* > "{tmp_path}/before" && '
        f'"{COORDTOOL}" simulate --scenario spaceball --out "{out}" 2> "{tmp_path}/err"; '
        f'echo $? > "{tmp_path}/rc"; sha256sum "{out}"/* > "{tmp_path}/after"; '
        f'ls -A "{disk}" > "{tmp_path}/left"'
    )
    result = _in_private_tmpfs(disk, size_kb, script)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "rc").read_text().strip() == "1"
    assert_one_line_error((tmp_path / "err").read_text(), str(out), "No space left on device")
    assert (tmp_path / "after").read_text() == (tmp_path / "before").read_text()
    assert (tmp_path / "left").read_text().split() == ["run"]  # no temporary folder, no lock


def test_a_read_only_file_system_is_refused_before_the_run(tmp_path: Path) -> None:
    disk = tmp_path / "disk"
    disk.mkdir()
    probe = _in_private_tmpfs(disk, 64, "true", ",ro")
    assert probe.returncode == 0, f"the test needs unshare --user --mount: {probe.stderr}"
    script = (
        f'"{COORDTOOL}" simulate --scenario spaceball --out "{disk}/run" 2> "{tmp_path}/err"; '
        f'echo $? > "{tmp_path}/rc"; ls -A "{disk}" > "{tmp_path}/left"'
    )
    started = time.monotonic()
    assert _in_private_tmpfs(disk, 64, script, ",ro").returncode == 0
    assert time.monotonic() - started < 60  # refused before simulating 30 s of spaceball
    assert (tmp_path / "rc").read_text().strip() == "1"
    assert_one_line_error((tmp_path / "err").read_text(), f"--out {disk}/run", "not writable")
    assert (tmp_path / "left").read_text() == ""
