"""The server the local cluster's workers fork from: a copy of this process, made warm.

multiprocessing's ``forkserver`` starts a new interpreter that imports its preload list
(Dask and coordtool's runner: about 0.4 s of CPU, before the first worker can fork). The
client has imported all of it already, so here the server is a fork of the client, made
while the client runs one Python thread: no Python lock can be held by a thread that does
not exist in the copy (the native threads of OpenBLAS and jemalloc, started by numpy and
pyarrow at import, take and release their locks around a fork through their own fork
handlers, as under multiprocessing's "fork" method). The server then forks the workers
from its own single thread, as the stdlib's does. Where that cannot be done safely
(another Python thread runs, e.g. a progress bar or a Dask client; a Python whose
forkserver differs from the one this was written against), the stdlib's server is
started instead: same workers, imports paid once more.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import socket
import sys
import threading
from collections.abc import Iterable, Sequence
from enum import StrEnum
from multiprocessing import connection, forkserver, resource_tracker, util
from typing import Any

__all__ = ["PRELOAD", "ServerStart", "start_worker_server"]

PRELOAD = ("distributed", "coordtool.sweep.batch", "coordtool.sweep.workers")
"""What a worker needs imported before its first task (the server has it, so do workers)."""

_STDLIB_FIELDS = ("_forkserver_address", "_forkserver_alive_fd", "_forkserver_pid", "_lock")


class ServerStart(StrEnum):
    """How ``start_worker_server`` found or made the server."""

    RUNNING = "running"  # one was running already (an earlier cluster of this process)
    FORKED = "forked"  # a fork of this process
    EXECUTED = "executed"  # the stdlib's: a new interpreter importing PRELOAD


def _can_fork() -> bool:
    """One Python thread, and the stdlib's server keeps its state where this expects it."""
    server = getattr(forkserver, "_forkserver", None)
    return (
        threading.active_count() == 1
        and sys.version_info < (3, 14)  # 3.14 adds an authentication key to the protocol
        and server is not None
        and all(hasattr(server, name) for name in _STDLIB_FIELDS)
    )


def _running(server: Any) -> bool:
    pid = server._forkserver_pid
    return pid is not None and os.waitpid(pid, os.WNOHANG)[0] == 0


def _open_fds() -> list[int]:
    """This process's open file descriptors."""
    with contextlib.suppress(OSError):
        return [int(fd) for fd in os.listdir("/proc/self/fd")]
    found = []
    for fd in range(os.sysconf("SC_OPEN_MAX")):
        with contextlib.suppress(OSError):
            os.fstat(fd)
            found.append(fd)
    return found


def _release_fds_except(keep: Iterable[int]) -> None:
    """Let go of every descriptor but ``keep`` (those a new interpreter would not inherit).

    Each is pointed at /dev/null rather than closed: an object copied from the client (a
    log handler, a file) that still holds its number then writes nowhere, instead of into
    whatever would have reused the number; the client's files, pipes and sockets are
    released all the same.
    """
    null = os.open(os.devnull, os.O_RDWR)
    for fd in _open_fds():
        if fd not in keep and fd != null:
            with contextlib.suppress(OSError):  # e.g. the listing's own descriptor
                os.dup2(null, fd, inheritable=False)
    os.close(null)


def _serve(listener_fd: int, alive_r: int, preload: Sequence[str]) -> None:
    """In the forked server: close what it must not hold, then the stdlib's server loop."""
    code = 0
    try:
        _release_fds_except((0, 1, 2, listener_fd, alive_r))
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the client's; workers inherit
        forkserver.main(listener_fd, alive_r, list(preload))
    except SystemExit:  # the loop's end: every client process has gone
        pass
    except BaseException:
        code = 1
        with contextlib.suppress(Exception):  # stderr is the client's, still open
            sys.excepthook(*sys.exc_info())
            sys.stderr.flush()
    finally:
        os._exit(code)  # never the client's atexit handlers, finalizers or buffered output


def _fork_server(server: Any, preload: Sequence[str]) -> None:
    """The stdlib's ``ensure_running`` with a fork where it starts an interpreter."""
    resource_tracker.ensure_running()
    with socket.socket(socket.AF_UNIX) as listener:
        address = connection.arbitrary_address("AF_UNIX")  # type: ignore[attr-defined]
        listener.bind(address)
        if not util.is_abstract_socket_namespace(address):
            os.chmod(address, 0o600)
        listener.listen()
        alive_r, alive_w = os.pipe()  # every client process holds alive_w; EOF stops it
        for stream in (sys.stdout, sys.stderr):  # else the copies would print it again
            with contextlib.suppress(Exception):
                stream.flush()
        try:
            pid = os.fork()
        except BaseException:
            os.close(alive_r)
            os.close(alive_w)
            raise
        if pid == 0:
            _serve(listener.fileno(), alive_r, preload)  # never returns
        os.close(alive_r)
    server._forkserver_address = address
    server._forkserver_alive_fd = alive_w
    server._forkserver_pid = pid


def start_worker_server(preload: Sequence[str] = PRELOAD) -> ServerStart:
    """Make sure the forkserver of the local workers runs, forked from this process if safe.

    Call it early, before the progress bar or a Dask client starts a thread; later calls
    (every local cluster makes one) find it running. Ctrl-C does not reach it or its workers.
    The modules of ``preload`` are imported here first, so that a forked server has them.
    """
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(list(preload))
    server: Any = getattr(forkserver, "_forkserver", None)
    if not _can_fork():
        previous = None
        if threading.current_thread() is threading.main_thread():
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # inherited through exec
        try:
            was_running = _running(server) if hasattr(server, "_forkserver_pid") else False
            forkserver.ensure_running()
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        return ServerStart.RUNNING if was_running else ServerStart.EXECUTED
    # One thread: nothing can race here, and the server's lock is not taken (the copy
    # would hold it forever, and a worker starting a forkserver of its own would hang).
    if _running(server):
        return ServerStart.RUNNING
    if server._forkserver_pid is not None:  # it died: forget it, as the stdlib does
        os.close(server._forkserver_alive_fd)
        server._forkserver_address = server._forkserver_alive_fd = None
        server._forkserver_pid = None
    for name in preload:
        __import__(name)
    _fork_server(server, preload)
    return ServerStart.FORKED
