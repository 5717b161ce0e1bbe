"""`coordtool record` as a library call: connect, run the session, write the MCAP."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import threading
from collections.abc import Callable, Iterator, Mapping
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from coordtool.core.run_limits import check_run_size
from coordtool.errors import CoordtoolError
from coordtool.live.clock import Clock
from coordtool.live.display import block_text
from coordtool.live.protocol import DEFAULT_SOCKET, SpacenavClient
from coordtool.live.recording import LiveRecording, LiveStatus
from coordtool.live.session import RecordSession
from coordtool.live.settings import RecordSettings, load_record_settings, record_controllers
from coordtool.logs.mcap_writer import JoyMessage, write_trace_log
from coordtool.logs.run_topics import DEFAULT_TF_RATE_HZ, check_tf_rate
from coordtool.settings.robot import load_robot

__all__ = [
    "RECORD_METADATA",
    "SOCKET_ENV",
    "RecordOptions",
    "record_to_mcap",
    "socket_path",
    "stop_on_signals",
]

SOCKET_ENV = "SPNAV_SOCKET"
RECORD_METADATA = "coordtool.record"  # MCAP metadata record of the session
_NS = 1_000_000_000


@dataclass(frozen=True, slots=True)
class RecordOptions:
    """`coordtool record` options.

    Attributes:
        socket: spacenavd's socket; None = $SPNAV_SOCKET, else /var/run/spnav.sock.
        duration_s: session length [s]; None = until Ctrl-C or the daemon goes away.
        controller: a controller's name (built-in, entry point or module:Class) or "both";
            None = the record TOML's (perceptive).
        config: a record TOML (docs/record.md); None = defaults.
        robot: robot TOML; None = the shipped msu robot.
        tf_rate_hz: the most /tf messages a second per controller in the log.
    """

    socket: Path | None = None
    duration_s: float | None = None
    controller: str | None = None
    config: Path | None = None
    robot: Path | None = None
    tf_rate_hz: float = DEFAULT_TF_RATE_HZ

    def __post_init__(self) -> None:
        check_tf_rate(self.tf_rate_hz)  # duration_s: by record_to_mcap, against the rate


def socket_path(option: Path | None, environ: Mapping[str, str] = os.environ) -> Path:
    """The socket to use: the option, else $SPNAV_SOCKET, else /var/run/spnav.sock."""
    if option is not None:
        return Path(option)
    env = environ.get(SOCKET_ENV, "")
    return Path(env) if env else DEFAULT_SOCKET


@contextlib.contextmanager
def stop_on_signals(stop: threading.Event) -> Iterator[None]:
    """While inside, SIGINT and SIGTERM set `stop` instead of killing the process.

    Only in the main thread (elsewhere Python cannot install handlers); the previous
    handlers come back on exit, so a Ctrl-C after the session interrupts as usual.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

    def handler(signum: int, frame: object) -> None:
        stop.set()

    for sig in previous:
        signal.signal(sig, handler)
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def _metadata(recording: LiveRecording, settings: RecordSettings) -> dict[str, str]:
    """How the session ran, for whoever replays it (all strings, as MCAP wants)."""
    return {
        "controllers": ",".join(t.controller for t in recording.traces),
        "rate_hz": repr(settings.rate_hz),
        "seed": str(settings.seed),
        "blocks": " ".join(block_text(e) for e in recording.blocks()),
        "stop_reason": recording.stop_reason,
        "socket": recording.socket,
        "plant": json.dumps(asdict(settings.plant)),
        "controller": json.dumps(asdict(settings.control)),
        "spacenav": json.dumps(asdict(settings.spacenav)),
        "buttons": json.dumps(asdict(settings.buttons)),
        "initial_base": json.dumps(settings.initial_base),
    }


def record_to_mcap(
    options: RecordOptions,
    out: Path,
    *,
    clock: Clock | None = None,
    stop: threading.Event | None = None,
    on_status: Callable[[LiveStatus], None] | None = None,
    on_writing: Callable[[LiveRecording], None] | None = None,
) -> LiveRecording:
    """Record a live session from spacenavd into an MCAP file.

    SIGINT (Ctrl-C) and SIGTERM end the session cleanly while it runs; so do the
    duration and the daemon going away. Whatever was received is then written; further
    SIGINT/SIGTERM while writing are ignored so that the recording is not lost.

    Args:
        options: the command's options.
        out: the .mcap file (checked by the app: app.outputs.check_out); written
            atomically after the session.
        clock: the pace (real time by default).
        stop: set it to end the session; one is made if None.
        on_status: told the live status a few times a second.
        on_writing: told the recording when the session has ended and writing starts.

    Returns:
        The recording (its timing, stop reason and event counts).

    Raises:
        SpacenavUnavailableError: no daemon at the socket (the message names it and how
            to start spacenavd).
        CoordtoolError: bad options or settings, or the output cannot be written.
    """
    out = Path(out)
    settings = load_record_settings(options.config)
    if options.controller is not None:
        settings = replace(
            settings, controllers=record_controllers((options.controller,), "--controller")
        )
    if options.duration_s is not None:  # before connecting: the one check of it
        check_run_size(options.duration_s, settings.rate_hz, "--duration")
    robot = load_robot(options.robot)
    stop = stop if stop is not None else threading.Event()
    # The handlers stay while the file is written: a Ctrl-C too many must not lose it.
    with stop_on_signals(stop):
        with SpacenavClient(socket_path(options.socket)) as client:
            session = RecordSession(
                client,
                robot,
                settings,
                duration_s=options.duration_s,
                clock=clock,
                stop=stop,
                on_status=on_status,
            )
            recording = session.run()
        if on_writing is not None:
            on_writing(recording)
        t0 = recording.wall_t0_ns
        joy = [
            JoyMessage(t0 + round(j.t_s * _NS), j.axes.tolist(), j.buttons) for j in recording.joy
        ]
        try:
            write_trace_log(
                out,
                robot,
                recording.traces,
                recording.commands(),
                t0_ns=t0,
                tf_rate_hz=options.tf_rate_hz,
                joy=joy,
                metadata={RECORD_METADATA: _metadata(recording, settings)},
            )
        except OSError as err:
            raise CoordtoolError(f"{out}: cannot write the recording ({err})") from err
    return recording
