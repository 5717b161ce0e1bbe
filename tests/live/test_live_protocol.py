"""spacenavd's wire format and the client: byte layout, split reads, absent daemons."""

from __future__ import annotations

import socket
import struct
import time

import pytest

from coordtool.live.protocol import (
    EVENT_SIZE,
    ButtonEvent,
    MotionEvent,
    SpacenavClient,
    SpacenavUnavailableError,
    decode_event,
    encode_event,
)


def test_event_is_eight_native_int32() -> None:
    motion = MotionEvent(1, -2, 3, -4, 5, -6, 16)
    data = encode_event(motion)
    assert EVENT_SIZE == 32
    assert struct.unpack("@8i", data) == (0, 1, -2, 3, -4, 5, -6, 16)
    assert decode_event(data) == motion
    assert struct.unpack("@8i", encode_event(ButtonEvent(3, True)))[:2] == (1, 3)
    assert struct.unpack("@8i", encode_event(ButtonEvent(3, False)))[:2] == (2, 3)
    assert decode_event(struct.pack("@8i", 2, 1, 0, 0, 0, 0, 0, 0)) == ButtonEvent(1, False)


def test_unknown_type_is_an_error() -> None:
    with pytest.raises(SpacenavUnavailableError, match="unknown type 7"):
        decode_event(struct.pack("@8i", 7, 0, 0, 0, 0, 0, 0, 0))


def test_events_split_across_reads_and_daemon_gone(sock_dir) -> None:
    path = sock_dir / "s.sock"
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(str(path))
    server.listen(1)
    with SpacenavClient(path) as client:
        conn, _ = server.accept()
        data = encode_event(MotionEvent(10, 20, 30, 40, 50, 60, 8)) + encode_event(
            ButtonEvent(0, True)
        )
        conn.sendall(data[:5])
        time.sleep(0.02)
        assert client.poll() == []
        conn.sendall(data[5:40])
        time.sleep(0.02)
        assert client.poll() == [MotionEvent(10, 20, 30, 40, 50, 60, 8)]
        conn.sendall(data[40:])
        conn.sendall(b"\x01\x02\x03")  # a partial event, then the daemon dies
        conn.close()
        server.close()
        time.sleep(0.02)
        assert client.poll() == [ButtonEvent(0, True)]
        assert client.closed
        assert client.bytes_discarded == 3
        assert client.poll() == []


def test_no_socket_names_path_and_how_to_start(sock_dir) -> None:
    path = sock_dir / "absent.sock"
    with pytest.raises(SpacenavUnavailableError) as info:
        SpacenavClient(path)
    text = str(info.value)
    assert str(path) in text and "no such socket" in text
    assert "sudo spacenavd" in text and "systemctl start spacenavd" in text
    assert "\n" not in text


def test_stale_socket_file_is_refused(sock_dir) -> None:
    path = sock_dir / "stale.sock"
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.bind(str(path))
    s.close()  # the file stays, nobody listens: a daemon that crashed
    with pytest.raises(SpacenavUnavailableError, match="nothing listens there"):
        SpacenavClient(path)
