"""Text of the live terminal line and of the end-of-session summary (the CLI prints them)."""

from __future__ import annotations

import math

from coordtool.core.commands import BlockEvent
from coordtool.live.recording import LiveRecording, LiveStatus

__all__ = ["block_text", "status_line", "summary_lines"]


def _seconds(t_s: float) -> str:
    return f"{t_s:.6f}".rstrip("0").rstrip(".")


def block_text(event: BlockEvent) -> str:
    """The `--block` text of an event, e.g. ``base:1.215-2.005``."""
    return f"{event.target.value}:{_seconds(event.start_s)}-{_seconds(event.end_s)}"


def _mm(value_m: float) -> str:
    return "-" if not math.isfinite(value_m) else f"{value_m * 1e3:.1f} mm"


def status_line(status: LiveStatus) -> str:
    """One short line: time, each controller's EE error and s*, blocking, overruns."""
    parts = [f"t {status.t_s:.2f} s"]
    for c in status.controllers:
        s_star = "" if not math.isfinite(c.s_star_m) else f" s* {c.s_star_m:.3f} m"
        parts.append(f"{c.name} e {_mm(c.e_pos_m)}{s_star}")
    blocked = [n for n, b in (("base", status.blocked_base), ("arm", status.blocked_arm)) if b]
    if blocked:
        parts.append(" ".join(blocked) + " blocked")
    if status.overruns:
        parts.append(f"{status.overruns} overruns")
    if status.daemon_lost:
        parts.append("spacenavd gone")
    return "  ".join(parts)


def summary_lines(recording: LiveRecording) -> list[str]:
    """What the session was: its end, length, events and how well it kept time."""
    tm = recording.timing
    lines = [
        f"recorded {recording.duration_s:.2f} s ({recording.steps} steps at "
        f"{1 / recording.dt_s:g} Hz) from {recording.socket}; stopped: {recording.stop_reason}",
        f"events: {recording.motion_events} motion, {recording.button_events} button"
        + (
            f"; {recording.bytes_discarded} unread bytes dropped"
            if recording.bytes_discarded
            else ""
        ),
    ]
    blocks = recording.blocks()
    if blocks:
        flags = " ".join(f"--block {block_text(e)}" for e in blocks)
        lines.append(f"obstacles by button; replay them with: {flags}")
    if recording.reader_error:
        lines.append(f"reading stopped: {recording.reader_error}")
    if tm.steps:
        lines.append(
            f"timing: wake-up late mean {tm.late_mean_s * 1e3:.2f} ms, p99 "
            f"{tm.late_p99_s * 1e3:.2f} ms, max {tm.late_max_s * 1e3:.2f} ms; step "
            f"{tm.compute_mean_s * 1e3:.2f} ms mean, {tm.compute_max_s * 1e3:.2f} ms max; "
            f"overruns {tm.overruns} of {tm.steps}; resyncs {tm.resyncs}"
        )
    return lines
