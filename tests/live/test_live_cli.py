"""`coordtool record` end to end, in real time, against a fake spacenavd on a real socket."""

from __future__ import annotations

import signal
import time
from pathlib import Path

import numpy as np
import pytest

from coordtool.live.mapping import SpacenavMapping, normalised_axes
from coordtool.live.protocol import ButtonEvent, MotionEvent
from tests.live.fake_spacenavd import FakeSpacenavd, Scripted
from tests.live.mcap_check import ROBOT_TOPICS, read_all, twist_rows
from tests.support.cli import CliResult, assert_one_line_error, run_cli, start_cli

A = MotionEvent(x=0, y=0, z=512, rx=0, ry=0, rz=0, period_ms=20)  # full forward
B = MotionEvent(x=-256, y=0, z=0, rx=0, ry=0, rz=-256, period_ms=20)  # left, turning right
SCALE = SpacenavMapping().scale


def twist_of(event: MotionEvent) -> tuple[float, ...]:
    return tuple(normalised_axes(event, 512.0) * SCALE)


def stream(event: MotionEvent, t0_s: float, t1_s: float) -> list[Scripted]:
    """The event every 20 ms over [t0, t1), as a SpaceMouse held still streams it."""
    return [Scripted(t, event) for t in np.arange(t0_s, t1_s, 0.02)]


def record_cli(
    args: list[str],
    env: dict[str, str] | None = None,
    interrupt: tuple[FakeSpacenavd, float] | None = None,
) -> CliResult:
    """`coordtool ARGS` to its end, with a SIGINT once it has connected to the daemon."""
    proc = start_cli(*args, env=env)
    if interrupt is not None:
        daemon, after_s = interrupt
        if not daemon.wait_connected(90.0):
            proc.kill()
            raise AssertionError(f"record never connected: {proc.communicate()}")
        time.sleep(after_s)  # connected: the SIGINT handler is in place
        proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    return CliResult(proc.returncode, out, err)


def distinct(rows: list[tuple[float, ...]]) -> list[tuple[float, ...]]:
    """Consecutive duplicates collapsed, leading zeros (before the first event) dropped."""
    out: list[tuple[float, ...]] = []
    for r in rows:
        if not out or not np.allclose(r, out[-1]):
            out.append(r)
    while out and not np.any(out[0]):
        out.pop(0)
    return out


@pytest.mark.slow
def test_record_real_time_both_controllers(sock_dir: Path) -> None:
    script = [
        *stream(A, 0.1, 0.7),
        *stream(B, 0.7, 1.1),
        Scripted(0.3, ButtonEvent(0, True)),
        Scripted(0.35, ButtonEvent(0, False)),
    ]
    d = FakeSpacenavd(sock_dir / "spnav.sock", script, die=False)
    d.start_realtime()
    out = sock_dir / "live.mcap"
    try:
        res = record_cli(
            [
                "record",
                "--spacenav",
                "--socket",
                str(d.path),
                "--duration",
                "1.6",
                "--controller",
                "both",
                "--out",
                str(out),
            ]
        )
    finally:
        d.close()
    assert res.returncode == 0, res.stderr
    assert "stopped: duration reached" in res.stdout
    assert "160 steps at 100 Hz" in res.stdout
    assert f"{len(script) - 2} motion, 2 button" in res.stdout
    msgs = read_all(out)
    zero = (0.0,) * 6
    assert distinct(twist_rows(msgs)) == [twist_of(A), twist_of(B), zero]
    for name in ("traditional", "perceptive"):
        for topic in ROBOT_TOPICS:
            assert len(msgs[f"/{name}/{topic}"]) == 160
    assert any(1 in m.buttons for _, m in msgs["/spacenav/joy"])


def test_no_daemon_is_one_line_and_exit_1(sock_dir: Path) -> None:
    """In process (the entry point itself, as the console script calls it): fast."""
    path = sock_dir / "nobody.sock"
    out = sock_dir / "x.mcap"
    result = run_cli(
        "record", "--spacenav", "--out", out, env={"SPNAV_SOCKET": str(path)}, in_process=True
    )
    line = assert_one_line_error(result, "sudo spacenavd")
    assert line.startswith(f"error: no spacenavd at {path} (no such socket)")
    assert not out.exists()


@pytest.mark.parametrize("rate", ["0", "-1", "nan", "1e-300"])
def test_a_bad_tf_rate_is_one_line_before_connecting(sock_dir: Path, rate: str) -> None:
    out = sock_dir / "x.mcap"
    result = run_cli(
        "record", "--spacenav", "--tf-rate", rate, "--out", out,
        env={"SPNAV_SOCKET": str(sock_dir / "nobody.sock")}, in_process=True,
    )  # fmt: skip
    assert_one_line_error(result, f"--tf-rate {float(rate)}: expected a positive number of Hz")
    assert not out.exists()


@pytest.mark.slow
def test_daemon_dies_mid_stream_socket_from_environment(sock_dir: Path) -> None:
    script = [*stream(A, 0.05, 0.45), *stream(B, 0.45, 0.65)]
    d = FakeSpacenavd(sock_dir / "env.sock", script, die=True, tail=b"\x07" * 20)
    d.start_realtime()
    out = sock_dir / "died.mcap"
    try:
        res = record_cli(
            ["record", "--spacenav", "--out", str(out)], env={"SPNAV_SOCKET": str(d.path)}
        )
    finally:
        d.close()
    assert res.returncode == 0, res.stderr
    assert "stopped: spacenavd went away" in res.stdout
    assert f"{len(script)} motion" in res.stdout and "20 unread bytes dropped" in res.stdout
    msgs = read_all(out)
    rows = twist_rows(msgs)
    assert distinct(rows)[:2] == [twist_of(A), twist_of(B)]
    assert np.allclose(rows[-2], twist_of(B))  # the last event received is in the log
    assert len(msgs["/perceptive/joint_states"]) == len(rows) - 1
    assert "/traditional/joint_states" not in msgs  # perceptive is the default


@pytest.mark.slow
def test_ctrl_c_finishes_the_file(sock_dir: Path) -> None:
    d = FakeSpacenavd(sock_dir / "int.sock", stream(A, 0.05, 30.0), die=False)
    d.start_realtime()
    out = sock_dir / "int.mcap"
    try:
        res = record_cli(
            ["record", "--spacenav", "--socket", str(d.path), "--out", str(out)], interrupt=(d, 0.6)
        )
    finally:
        d.close()
    assert res.returncode == 0, res.stderr
    assert "stopped: interrupted" in res.stdout
    msgs = read_all(out)
    assert len(msgs["/perceptive/joint_states"]) > 20
    assert twist_of(A) in [tuple(r) for r in twist_rows(msgs)]


def test_without_spacenav_is_a_usage_error(sock_dir: Path) -> None:
    out = sock_dir / "x.mcap"
    result = run_cli("record", "--out", out, in_process=True)
    assert_one_line_error(result, "--spacenav", "coordtool record --help")
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "line"),
    [
        (
            ("--duration", "-1"),
            "error: --duration: duration -1 s: expected a positive number of seconds, at most "
            "3600 (the outputs grow with every step)",
        ),
        (
            ("--duration", "3000", "--config", "{fast}"),
            "error: --duration: 3000 s at 2000 Hz is 6e+06 steps; expected at most 2e+06 (the "
            "outputs grow with every step): shorten it or lower the rate",
        ),
        (
            ("--controller", "fancy"),
            "error: --controller 'fancy': unknown controller; expected ",
        ),
        (
            ("--controller", "traditional", "--config", "{twice}"),
            "error: {twice}: controllers 'coordtool.core.control:TraditionalController': a "
            "second controller named 'traditional'; expected each controller once",
        ),
    ],
    ids=["duration", "steps", "controller", "toml-twice"],
)
def test_bad_duration_or_controllers_are_one_line_naming_their_source(
    sock_dir: Path, args: tuple[str, ...], line: str
) -> None:
    """Each is checked once, where it is given, before connecting (the socket is absent)."""
    (sock_dir / "fast.toml").write_text("rate_hz = 2000\n")
    (sock_dir / "twice.toml").write_text(
        'controllers = ["traditional", "coordtool.core.control:TraditionalController"]\n'
    )
    names = {"fast": str(sock_dir / "fast.toml"), "twice": str(sock_dir / "twice.toml")}
    out = sock_dir / "x.mcap"
    result = run_cli(
        "record", "--spacenav", *(a.format(**names) for a in args), "--out", out,
        env={"SPNAV_SOCKET": str(sock_dir / "nobody.sock")}, in_process=True,
    )  # fmt: skip
    assert assert_one_line_error(result).startswith(line.format(**names))
    assert not out.exists()
