"""The spacenavd UNIX-socket protocol: 8 int32 per event, a client that reads them."""

from __future__ import annotations

import errno
import socket
import struct
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path

from coordtool.errors import CoordtoolError

__all__ = [
    "DEFAULT_SOCKET",
    "EVENT_SIZE",
    "ButtonEvent",
    "Event",
    "EventType",
    "MotionEvent",
    "SpacenavClient",
    "SpacenavUnavailableError",
    "decode_event",
    "encode_event",
]

DEFAULT_SOCKET = Path("/var/run/spnav.sock")
_FORMAT = "=8i"  # host byte order, standard 4-byte ints (libspnav sends int[8])
EVENT_SIZE = struct.calcsize(_FORMAT)
_HOW_TO_START = (
    "start it with `sudo spacenavd` (or `sudo systemctl start spacenavd`), "
    "or point --socket / $SPNAV_SOCKET at its socket"
)


class SpacenavUnavailableError(CoordtoolError):
    """No spacenavd answers at the socket (or it cannot be opened)."""


class EventType(IntEnum):
    """First int of every event (libspnav's UEV_MOTION, UEV_PRESS, UEV_RELEASE)."""

    MOTION = 0
    PRESS = 1
    RELEASE = 2


@dataclass(frozen=True, slots=True)
class MotionEvent:
    """Puck deflection, device units (about -512..512 at full scale).

    Attributes:
        x, y, z: translation axes as spacenavd reports them.
        rx, ry, rz: rotation axes.
        period_ms: milliseconds since the previous motion event.
    """

    x: int
    y: int
    z: int
    rx: int
    ry: int
    rz: int
    period_ms: int

    @property
    def axes(self) -> tuple[int, int, int, int, int, int]:
        """(x, y, z, rx, ry, rz)."""
        return self.x, self.y, self.z, self.rx, self.ry, self.rz


@dataclass(frozen=True, slots=True)
class ButtonEvent:
    """A button pressed (pressed=True) or released."""

    button: int
    pressed: bool


Event = MotionEvent | ButtonEvent


def decode_event(data: bytes) -> Event:
    """One event from its EVENT_SIZE bytes.

    Raises:
        SpacenavUnavailableError: the event type is unknown (not a spacenavd socket).
    """
    kind, *rest = struct.unpack(_FORMAT, data)
    if kind == EventType.MOTION:
        return MotionEvent(*rest)
    if kind in (EventType.PRESS, EventType.RELEASE):
        return ButtonEvent(button=rest[0], pressed=kind == EventType.PRESS)
    raise SpacenavUnavailableError(
        f"spacenavd sent an event of unknown type {kind}; expected 0 (motion), "
        "1 (press) or 2 (release)"
    )


def encode_event(event: Event) -> bytes:
    """The EVENT_SIZE bytes spacenavd sends for an event (what a fake daemon writes)."""
    if isinstance(event, MotionEvent):
        return struct.pack(_FORMAT, EventType.MOTION, *event.axes, event.period_ms)
    kind = EventType.PRESS if event.pressed else EventType.RELEASE
    return struct.pack(_FORMAT, kind, event.button, 0, 0, 0, 0, 0, 0)


class SpacenavClient:
    """A connection to spacenavd; reads events without blocking.

    Use as a context manager, or call close(). After the daemon goes away, `closed` is
    True and poll() returns what was received before. An event of unknown type ends the
    reading the same way (the stream cannot be trusted after it), with `error` set.
    """

    def __init__(self, path: Path) -> None:
        """Connect to the daemon's socket.

        Raises:
            SpacenavUnavailableError: nothing listens at path; the message names the path
                and how to start spacenavd.
        """
        self.path = Path(path)
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            self._sock.connect(str(self.path))
        except OSError as err:
            self._sock.close()
            raise SpacenavUnavailableError(_connect_failure(self.path, err)) from err
        self._sock.setblocking(False)
        self._buffer = bytearray()
        self.closed = False
        self.error: str | None = None  # why reading stopped, when not the daemon's end
        self.bytes_discarded = 0  # bytes left unread when the connection ended

    def fileno(self) -> int:
        """The socket's descriptor (for select)."""
        return self._sock.fileno()

    def poll(self) -> list[Event]:
        """Every whole event received since the last call; never blocks."""
        while not self.closed:
            try:
                chunk = self._sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # ECONNRESET and the like: the daemon is gone
                chunk = b""
            if not chunk:
                self.closed = True
                break
            self._buffer += chunk
        n = len(self._buffer) // EVENT_SIZE
        events: list[Event] = []
        for i in range(n):
            try:
                events.append(
                    decode_event(bytes(self._buffer[i * EVENT_SIZE : (i + 1) * EVENT_SIZE]))
                )
            except SpacenavUnavailableError as err:  # misaligned or not spacenavd: stop here
                self.error = str(err)
                self.closed = True
                self.bytes_discarded = len(self._buffer) - i * EVENT_SIZE
                self._buffer.clear()
                return events
        del self._buffer[: n * EVENT_SIZE]
        if self.closed:
            self.bytes_discarded = len(self._buffer)
        return events

    def close(self) -> None:
        """Close the connection."""
        self._sock.close()

    def __enter__(self) -> SpacenavClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _connect_failure(path: Path, err: OSError) -> str:
    """One line saying why the socket did not answer, naming it, and what to do."""
    if err.errno == errno.ENOENT:
        why = "no such socket"
    elif err.errno == errno.ECONNREFUSED:
        why = "nothing listens there"
    elif err.errno in (errno.EACCES, errno.EPERM):
        return f"cannot open spacenavd's socket {path}: permission denied"
    elif err.errno == errno.ENOTSOCK:
        why = "not a socket"
    else:
        why = err.strerror or str(err)
    return f"no spacenavd at {path} ({why}); {_HOW_TO_START}"
