"""A live link: bytes from TCP, a serial port or stdin, decoded as they come."""

from __future__ import annotations

import socket
import sys
import time
from collections.abc import Callable, Iterator

from .dictionary import Dictionary
from .records import FrameRecord, check_dictionary
from .wire import DecodeError, FrameDecoder


class LinkError(Exception):
    """The live source could not be opened or read."""


def tcp_source(addr: str, timeout_s: float) -> Iterator[bytes]:
    """Connects now (a refused connection is a `LinkError` here), then yields what arrives
    until the peer closes or `timeout_s` passes in silence."""
    host, _, port = addr.rpartition(":")
    try:
        sock = socket.create_connection((host or "127.0.0.1", int(port)), timeout=timeout_s)
    except (OSError, ValueError) as e:
        raise LinkError(f"cannot connect to {addr}: {e}") from e

    def chunks() -> Iterator[bytes]:
        with sock:
            while True:
                try:
                    data = sock.recv(4096)
                except TimeoutError:
                    return  # idle for timeout_s: the link is quiet, stop
                except OSError as e:
                    raise LinkError(f"{addr}: {e}") from e
                if not data:
                    return
                yield data

    return chunks()


def serial_source(path: str, baud: int, timeout_s: float) -> Iterator[bytes]:
    """Opens the port now (pyserial empties its input buffer on open), then yields what
    arrives until `timeout_s` passes in silence."""
    try:
        import serial  # pyserial: the optional dependency `dsr-ground[serial]`
    except ImportError as e:
        raise LinkError("a serial link needs pyserial: pip install 'dsr-ground[serial]'") from e
    try:
        port = serial.Serial(path, baudrate=baud, timeout=timeout_s)
    except (serial.SerialException, ValueError) as e:
        raise LinkError(f"cannot open {path}: {e}") from e

    def chunks() -> Iterator[bytes]:
        with port:
            while True:
                try:
                    data = port.read(4096)
                except serial.SerialException as e:
                    raise LinkError(f"{path}: {e}") from e
                if not data:
                    return
                yield data

    return chunks()


def stdin_source() -> Iterator[bytes]:
    while data := sys.stdin.buffer.read1(4096):
        yield data


def run(
    d: Dictionary,
    source: Iterator[bytes],
    on_frame: Callable[[FrameRecord], None],
    on_error: Callable[[DecodeError], None],
    max_frames: int | None = None,
    duration_s: float | None = None,
    direction: int = 1,
) -> FrameDecoder:
    """Decodes `source` until it ends, `max_frames` were delivered or `duration_s` passed."""
    dec = FrameDecoder(d)
    start = time.monotonic()
    for data in source:
        now = time.monotonic_ns()
        for out in dec.push(data):
            if isinstance(out, DecodeError):
                on_error(out)
                continue
            check_dictionary(d, out)
            on_frame(FrameRecord(now, direction, out))
            if max_frames is not None and dec.counters.frames_ok >= max_frames:
                return dec
        if duration_s is not None and time.monotonic() - start >= duration_s:
            break
    return dec
