"""The recording session against a fake spacenavd on a real socket, in lockstep time."""

from __future__ import annotations

import struct
import threading

import numpy as np
import pytest

from coordtool.core.commands import BlockEvent, BlockTarget
from coordtool.errors import BadConfigError
from coordtool.live import (
    RecordOptions,
    RecordSettings,
    StopReason,
    record_controllers,
    record_to_mcap,
)
from coordtool.live.protocol import (
    EVENT_SIZE,
    ButtonEvent,
    MotionEvent,
    SpacenavClient,
    SpacenavUnavailableError,
    encode_event,
)
from coordtool.live.session import RecordSession
from coordtool.logs import read_recording
from tests.live.fake_spacenavd import FakeSpacenavd, LockstepClock, Scripted
from tests.live.mcap_check import ROBOT_TOPICS, metadata, read_all, twist_rows
from tests.support.plugin_controller import StiffTracker

A = MotionEvent(x=-100, y=50, z=256, rx=20, ry=-40, rz=128, period_ms=8)
B = MotionEvent(x=300, y=0, z=-50, rx=0, ry=200, rz=0, period_ms=8)
# lin = (z, -x, y) / 512 * 0.1 m/s, ang = (rz, -rx, ry) / 512 * 0.3 rad/s (the defaults)
TWIST_A = [256 / 5120, 100 / 5120, 50 / 5120, 128 * 0.3 / 512, -20 * 0.3 / 512, -40 * 0.3 / 512]
TWIST_B = [-50 / 5120, -300 / 5120, 0.0, 0.0, 0.0, 200 * 0.3 / 512]

# Times sit between control steps (100 Hz) so that the step that receives each is clear:
# an event at 0.005 s is read by the step at 0.01 s.
SCRIPT = [
    *(Scripted(0.005 + 0.05 * i, A) for i in range(6)),  # A held 0.005..0.255
    Scripted(0.305, B),  # B, then nothing: idle 0.1 s after step 31
    Scripted(0.405, ButtonEvent(0, True)),  # toggles base blocking on at step 41
    Scripted(0.455, ButtonEvent(0, False)),
    Scripted(0.505, ButtonEvent(1, True)),  # arm blocked from step 51
    Scripted(0.555, ButtonEvent(1, False)),
    Scripted(0.605, ButtonEvent(0, True)),  # base free again at step 61; then the daemon dies
]


def expected_twists(n: int) -> np.ndarray:
    out = np.zeros((n, 6))
    out[1:31] = TWIST_A
    out[31:42] = TWIST_B  # received at 0.31 s, still fresh at 0.41 s, zero after
    return out


@pytest.fixture
def daemon(sock_dir):
    d = FakeSpacenavd(sock_dir / "spnav.sock", SCRIPT, die=True, tail=b"\x00" * 12)
    yield d
    d.close()


def test_recorded_twist_follows_the_scripted_events(daemon, sock_dir, robot) -> None:
    out = sock_dir / "rec.mcap"
    rec = record_to_mcap(
        RecordOptions(socket=daemon.path, controller="both"), out, clock=LockstepClock(daemon)
    )
    assert rec.stop_reason == StopReason.DAEMON_LOST
    assert rec.steps == 62 and rec.motion_events == 7 and rec.button_events == 5
    assert rec.bytes_discarded == 12
    np.testing.assert_allclose(rec.twist, expected_twists(62), atol=1e-15)
    np.testing.assert_allclose(rec.t_s, np.arange(62) * 0.01)
    for trace in rec.traces:
        assert trace.steps == 62
        assert not trace.blocked_base[:41].any() and trace.blocked_base[41:61].all()
        assert not trace.blocked_base[61]
        assert not trace.blocked_arm[:51].any() and trace.blocked_arm[51:].all()
    # Joy: the initial state, every step that received events, and the idle zeroing at 42
    joy_steps = [round(j.t_s * 100) for j in rec.joy]
    assert joy_steps == [0, 1, 6, 11, 16, 21, 26, 31, 41, 42, 46, 51, 56, 61]
    by_step = dict(zip(joy_steps, rec.joy, strict=True))
    np.testing.assert_allclose(by_step[31].axes, [-50 / 512, -300 / 512, 0, 0, 0, 200 / 512])
    assert by_step[41].buttons == (1, 0) and by_step[51].buttons == (0, 1)
    assert by_step[61].buttons == (1, 0)

    msgs = read_all(out)  # CRCs validated, every message decoded
    twists = np.array(twist_rows(msgs))
    np.testing.assert_allclose(twists[:-1], rec.twist, atol=1e-15)
    assert np.all(twists[-1] == 0)  # the operator lets go at the end
    joy = msgs["/spacenav/joy"]
    assert len(joy) == len(rec.joy)
    for (t_ns, m), sample in zip(joy, rec.joy, strict=True):
        np.testing.assert_allclose(m.axes, sample.axes, rtol=1e-6)  # float32 on the wire
        assert tuple(m.buttons) == sample.buttons
        assert t_ns == rec.wall_t0_ns + round(sample.t_s * 1e9)
    for name in ("traditional", "perceptive"):
        for topic in ROBOT_TOPICS:
            assert len(msgs[f"/{name}/{topic}"]) == 62, topic
    # /tf at 20 Hz of 62 steps at 100 Hz: steps 0, 5, ..., 60 and the last, per controller
    assert len(msgs["/tf"]) == 2 * (len(range(0, 62, 5)) + 1) == 28
    assert len(msgs["/tf_static"]) == 1 and len(msgs["/robot_description"]) == 1

    assert rec.blocks() == (
        BlockEvent(BlockTarget.BASE, 0.405, 0.605),
        BlockEvent(BlockTarget.ARM, 0.505, 0.615),  # still blocked at the end
    )
    meta = metadata(out)["coordtool.record"]
    assert meta["blocks"] == "base:0.405-0.605 arm:0.505-0.615"
    assert meta["controllers"] == "traditional,perceptive" and meta["rate_hz"] == "100.0"
    assert meta["stop_reason"] == "spacenavd went away"

    log = read_recording(out)  # what replay reads
    assert log.commands.topic == "/spacenav/twist"
    np.testing.assert_allclose(log.commands.twist[:-1], rec.twist, atol=1e-15)
    assert log.arm is not None and log.arm.q.shape == (62, robot.n_joints)


def test_duration_stops_with_the_daemon_still_there(sock_dir, robot) -> None:
    d = FakeSpacenavd(sock_dir / "s.sock", [Scripted(0.005, A)], die=False)
    try:
        with SpacenavClient(d.path) as client:
            rec = RecordSession(
                client, robot, RecordSettings(rate_hz=50), duration_s=0.5, clock=LockstepClock(d)
            ).run()
    finally:
        d.close()
    assert rec.stop_reason == StopReason.DURATION and rec.steps == 25
    assert rec.traces[0].controller == "perceptive"
    assert np.all(np.isfinite(rec.traces[0].s_star))  # the live line's s*
    np.testing.assert_allclose(rec.twist[1:7], [TWIST_A] * 6)  # read at 0.02 s, fresh to 0.12
    assert np.all(rec.twist[7:] == 0)  # idle after 0.1 s


def test_stop_event_ends_cleanly_and_status_is_reported(sock_dir) -> None:
    d = FakeSpacenavd(
        sock_dir / "s.sock", [Scripted(0.005 + 0.02 * i, A) for i in range(99)], die=False
    )
    stop = threading.Event()
    seen = []

    def on_status(status) -> None:
        seen.append(status)
        if status.t_s >= 0.3:
            stop.set()

    out = sock_dir / "stop.mcap"
    try:
        rec = record_to_mcap(
            RecordOptions(socket=d.path),
            out,
            clock=LockstepClock(d),
            stop=stop,
            on_status=on_status,
        )
    finally:
        d.close()
    assert rec.stop_reason == StopReason.INTERRUPTED
    assert len(seen) == 4 and [round(s.t_s, 2) for s in seen] == [0.09, 0.19, 0.29, 0.39][:4]
    assert seen[-1].controllers[0].name == "perceptive"
    assert np.isfinite(seen[-1].controllers[0].e_pos_m)
    assert rec.steps == 40
    msgs = read_all(out)
    assert len(msgs["/perceptive/joint_states"]) == 40


class StallingClock(LockstepClock):
    """Lockstep, but the 20th sleep wakes 1 s late (the machine stalled)."""

    def __init__(self, daemon) -> None:
        super().__init__(daemon)
        self.calls = 0

    def sleep_until(self, t_s: float) -> None:
        self.calls += 1
        super().sleep_until(t_s + (1.0 if self.calls == 20 else 0.0))


def test_a_stall_restarts_the_schedule_instead_of_a_burst(sock_dir, robot) -> None:
    d = FakeSpacenavd(sock_dir / "s.sock", [], die=False)
    clock = StallingClock(d)
    try:
        with SpacenavClient(d.path) as client:
            rec = RecordSession(
                client,
                robot,
                RecordSettings(controllers=record_controllers(["traditional"], "test")),
                duration_s=0.4,
                clock=clock,
            ).run()
    finally:
        d.close()
    assert rec.steps == 40 and rec.timing.resyncs == 1
    assert rec.timing.late_max_s == pytest.approx(1.0)
    assert rec.timing.late_p99_s < 1.0  # only the one step was late
    assert clock.t_s == pytest.approx(0.19 + 1.0 + 0.2)  # the schedule moved, no catch-up


def test_event_size_constant() -> None:
    assert EVENT_SIZE == 8 * 4


def test_bad_options_fail_before_connecting(sock_dir) -> None:
    absent = sock_dir / "absent.sock"  # connecting would fail differently
    with pytest.raises(BadConfigError, match=r"^--duration: duration -1 s: expected a positive"):
        record_to_mcap(RecordOptions(socket=absent, duration_s=-1.0), sock_dir / "x.mcap")
    with pytest.raises(BadConfigError, match="--controller 'fancy'"):
        record_to_mcap(RecordOptions(socket=absent, controller="fancy"), sock_dir / "x.mcap")
    with pytest.raises(SpacenavUnavailableError, match=str(absent)):
        record_to_mcap(RecordOptions(socket=absent), sock_dir / "x.mcap")
    assert not (sock_dir / "x.mcap").exists()


def test_unknown_event_type_ends_the_recording_cleanly(sock_dir) -> None:
    garbage = struct.pack("=8i", 9, 0, 0, 0, 0, 0, 0, 0) + encode_event(A)
    script = [Scripted(0.005, A), Scripted(0.205, B), Scripted(0.215, garbage)]
    d = FakeSpacenavd(sock_dir / "bad.sock", script, die=False)
    out = sock_dir / "bad.mcap"
    try:
        rec = record_to_mcap(RecordOptions(socket=d.path), out, clock=LockstepClock(d))
    finally:
        d.close()
    assert rec.stop_reason == StopReason.BAD_EVENT
    assert "unknown type 9" in rec.reader_error
    assert rec.bytes_discarded == 2 * EVENT_SIZE
    assert rec.steps == 23 and rec.motion_events == 2  # garbage read at step 22, the last
    np.testing.assert_allclose(rec.twist[-1], TWIST_B)
    msgs = read_all(out)
    assert len(msgs["/perceptive/joint_states"]) == 23


def test_a_plugin_controller_is_recorded_beside_a_built_in(sock_dir, robot) -> None:
    """--controller takes what simulate's --controllers takes: here module:Class."""
    d = FakeSpacenavd(sock_dir / "p.sock", [Scripted(0.005, A)], die=False)
    out = sock_dir / "plugin.mcap"
    plugin = f"{StiffTracker.__module__}:StiffTracker"
    options = RecordOptions(socket=d.path, duration_s=0.3, controller=plugin)
    try:
        rec = record_to_mcap(options, out, clock=LockstepClock(d))
        with SpacenavClient(d.path) as client:  # and beside a built-in, from the settings
            settings = RecordSettings(controllers=record_controllers(["traditional", plugin], "t"))
            both = RecordSession(client, robot, settings, duration_s=0.3, clock=LockstepClock(d))
            pair = both.run()
    finally:
        d.close()
    assert rec.steps == 30 and [t.controller for t in rec.traces] == ["stiff_tracker"]
    assert metadata(out)["coordtool.record"]["controllers"] == "stiff_tracker"
    msgs = read_all(out)
    for topic in ROBOT_TOPICS:
        assert len(msgs[f"/stiff_tracker/{topic}"]) == rec.steps
    assert [t.controller for t in pair.traces] == ["traditional", "stiff_tracker"]
    # the plug-in is the traditional law with a stiffer gain: same start, then apart
    trad, stiff = pair.traces
    np.testing.assert_array_equal(trad.pose[0], stiff.pose[0])
    assert not np.allclose(trad.u[5:], stiff.u[5:])


def test_a_bad_plugin_name_fails_before_connecting(sock_dir) -> None:
    absent = sock_dir / "absent.sock"
    name = f"{StiffTracker.__module__}:Nope"
    with pytest.raises(BadConfigError, match=f"--controller '{name}': module .* has no 'Nope'"):
        record_to_mcap(RecordOptions(socket=absent, controller=name), sock_dir / "x.mcap")
    assert not (sock_dir / "x.mcap").exists()


def test_a_session_without_duration_ends_at_the_longest_run(sock_dir, robot, monkeypatch):
    """Until Ctrl-C, but not past core.run_limits.MAX_DURATION_S (every step is held)."""
    monkeypatch.setattr("coordtool.live.session.MAX_DURATION_S", 0.3)
    d = FakeSpacenavd(sock_dir / "l.sock", [Scripted(0.005, A)], die=False)
    try:
        with SpacenavClient(d.path) as client:
            rec = RecordSession(client, robot, RecordSettings(), clock=LockstepClock(d)).run()
    finally:
        d.close()
    assert rec.stop_reason == StopReason.LIMIT and rec.steps == 30


def test_a_duration_over_the_longest_run_is_refused_before_connecting(sock_dir) -> None:
    absent = sock_dir / "absent.sock"
    with pytest.raises(BadConfigError, match=r"--duration: duration 1e\+06 s: .* at most 3600"):
        record_to_mcap(RecordOptions(socket=absent, duration_s=1e6), sock_dir / "x.mcap")
