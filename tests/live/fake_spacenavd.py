"""A fake spacenavd for the tests: a real UNIX-socket server that plays scripted events."""

from __future__ import annotations

import contextlib
import os
import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from coordtool.live.protocol import Event, encode_event


@dataclass(frozen=True)
class Scripted:
    """An event (or raw bytes, to send garbage) the daemon sends t_s after the client connects."""

    t_s: float
    event: Event | bytes


def _wire(item: Event | bytes) -> bytes:
    return item if isinstance(item, bytes) else encode_event(item)


class FakeSpacenavd:
    """Listens at a socket path, accepts one client and sends it a script of events.

    Two ways to play: `start_realtime()` sends each event at its time on a thread with
    real sleeps; `play_until(t)` (lockstep, for a test clock) sends every event due by t
    at once, so the bytes are in the client's socket buffer when it returns. After the
    script, the daemon either keeps the connection open (`die=False`) or goes away:
    optionally sends a partial event (`tail`), closes the connection and removes the
    socket, as a crashing or stopped spacenavd does.
    """

    def __init__(
        self, path: Path, script: list[Scripted], *, die: bool = True, tail: bytes = b""
    ) -> None:
        self.path = Path(path)
        self.script = sorted(script, key=lambda s: s.t_s)
        self.die, self.tail = die, tail
        self._server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._server.bind(str(self.path))
        self._server.listen(1)
        self._conn: socket.socket | None = None
        self._accepted = threading.Event()
        self._sent = 0
        self._thread: threading.Thread | None = None
        self._acceptor = threading.Thread(target=self._accept, daemon=True)
        self._acceptor.start()
        self.gone = False

    def _accept(self) -> None:
        with contextlib.suppress(OSError):
            self._conn, _ = self._server.accept()
        self._accepted.set()

    def play_until(self, t_s: float) -> None:
        """Lockstep: send every event due by t_s (relative to the connection)."""
        if not self._accepted.wait(5.0) or self._conn is None or self.gone:
            return
        while self._sent < len(self.script) and self.script[self._sent].t_s <= t_s + 1e-12:
            self._conn.sendall(_wire(self.script[self._sent].event))
            self._sent += 1
        if self._sent == len(self.script) and self.die:
            self.vanish()

    def start_realtime(self) -> None:
        """Play the script in real time on a thread, from the moment a client connects."""
        self._thread = threading.Thread(target=self._realtime, daemon=True)
        self._thread.start()

    def _realtime(self) -> None:
        if not self._accepted.wait(30.0) or self._conn is None:
            return
        t0 = time.perf_counter()
        for item in self.script:
            delay = t0 + item.t_s - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            try:
                self._conn.sendall(_wire(item.event))
            except OSError:
                return
            self._sent += 1
        if self.die:
            self.vanish()

    def vanish(self) -> None:
        """Go away: send the partial tail, close everything, remove the socket."""
        if self.gone:
            return
        self.gone = True
        if self._conn is not None:
            with contextlib.suppress(OSError):
                if self.tail:
                    self._conn.sendall(self.tail)
                self._conn.close()
        self._server.close()
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.path)

    def wait(self, timeout_s: float = 30.0) -> None:
        """Wait for the real-time script to finish."""
        if self._thread is not None:
            self._thread.join(timeout_s)

    def wait_connected(self, timeout_s: float = 30.0) -> bool:
        """Wait until a client has connected."""
        return self._accepted.wait(timeout_s) and self._conn is not None

    @property
    def sent(self) -> int:
        """Events sent so far."""
        return self._sent

    def close(self) -> None:
        """Stop (leaves no socket file behind)."""
        self.vanish()


class LockstepClock:
    """A test clock: sleeping to t plays the daemon's script up to t, then returns at once.

    Honest only because the events reach the client through the real socket before the
    session reads it; the session sees exactly what it would see in real time with a
    daemon that sends each event at its scripted time.
    """

    def __init__(self, daemon: FakeSpacenavd) -> None:
        self.daemon = daemon
        self.t_s = 0.0

    def now_s(self) -> float:
        return self.t_s

    def sleep_until(self, t_s: float) -> None:
        self.t_s = max(self.t_s, t_s)
        self.daemon.play_until(self.t_s)
