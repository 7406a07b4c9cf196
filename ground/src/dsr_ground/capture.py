"""Capture files (`sim-host run --record-link FILE`; docs/PROTOCOL.md section 11)."""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

MAGIC = b"HIL-CAP\n"
FORMAT_VERSION = 1
FILE_HEADER = struct.Struct("<8sHBBI")  # magic, format, protocol version, reserved, baud
RECORD_HEADER = struct.Struct("<QBBH")  # timestamp ns, direction, reserved, len
#: Direction byte: 0 host -> controller, 1 controller -> host.
DIRECTIONS = ("host_to_controller", "controller_to_host")


class CaptureError(Exception):
    """Not a capture file, or a damaged one."""


@dataclass(frozen=True)
class Record:
    """One recorded chunk of link bytes."""

    timestamp_ns: int
    direction: int
    data: bytes


@dataclass
class Capture:
    """A capture: its header and records. `truncated` when the file ended inside a
    record (the records before it are kept)."""

    protocol_version: int
    link_baud: int
    records: list[Record]
    truncated: bool


def read_capture(path: str | Path) -> Capture:
    data = Path(path).read_bytes()
    if len(data) < FILE_HEADER.size:
        raise CaptureError(f"{path}: {len(data)} bytes, shorter than the file header")
    magic, fmt, proto, _reserved, baud = FILE_HEADER.unpack_from(data)
    if magic != MAGIC:
        raise CaptureError(f"{path}: not a capture file (magic {magic!r})")
    if fmt != FORMAT_VERSION:
        raise CaptureError(f"{path}: capture format {fmt}, this reader knows {FORMAT_VERSION}")
    records, at, truncated = [], FILE_HEADER.size, False
    while at < len(data):
        if at + RECORD_HEADER.size > len(data):
            truncated = True
            break
        ts, direction, _r, n = RECORD_HEADER.unpack_from(data, at)
        if direction > 1:
            raise CaptureError(f"{path}: record at byte {at}: bad direction byte {direction}")
        start = at + RECORD_HEADER.size
        if start + n > len(data):
            truncated = True
            break
        records.append(Record(ts, direction, data[start : start + n]))
        at = start + n
    return Capture(proto, baud, records, truncated)
