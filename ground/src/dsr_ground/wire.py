"""Frames on the wire (docs/PROTOCOL.md, section 2): COBS, CRC-32C, header, payload by the
dictionary; a streaming decoder with the receive counters of section 8."""

from __future__ import annotations

import re
import struct
from dataclasses import dataclass, field, fields

import crc32c
from cobs import cobs

from .dictionary import STRUCT, Dictionary, MessageDef

HEADER = struct.Struct("<BBHH")  # version, type, seq, payload_len
CRC_LEN = 4
FRAME_OVERHEAD = HEADER.size + CRC_LEN


class DecodeError(Exception):
    """A rejected frame: `kind` is the name of its counter (section 8)."""

    def __init__(self, kind: str, detail: str):
        super().__init__(f"{kind}: {detail}")
        self.kind = kind
        self.detail = detail


@dataclass
class Counters:
    """The receive counters of docs/PROTOCOL.md section 8, as the Rust `Decoder` keeps them."""

    frames_ok: int = 0
    overlong: int = 0
    cobs_errors: int = 0
    too_short: int = 0
    crc_errors: int = 0
    length_mismatch: int = 0
    version_mismatch: int = 0
    handshake_version_mismatch: int = 0
    unknown_type: int = 0
    bad_length: int = 0
    invalid_field: int = 0
    seq_gaps: int = 0
    seq_duplicates: int = 0

    REJECTIONS = (
        "overlong",
        "cobs_errors",
        "too_short",
        "crc_errors",
        "length_mismatch",
        "version_mismatch",
        "unknown_type",
        "bad_length",
        "invalid_field",
    )

    def rejected(self) -> int:
        return sum(getattr(self, k) for k in self.REJECTIONS)

    def as_dict(self) -> dict[str, int]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass
class Frame:
    """A delivered frame and its payload's fields by name (`q[3]`, `key[1]`)."""

    version: int
    type: int
    name: str
    seq: int
    seq_check: str  # first, in_order, duplicate, gap
    values: dict[str, float | int] = field(default_factory=dict)


def _in_range(text: str, x: float) -> bool:
    """The dictionary's range notation (`[1, 2]`, `0 or [0.001, 10]`)."""
    for part in text.split(" or "):
        part = part.strip()
        m = re.fullmatch(r"([\[(])\s*(\S+)\s*,\s*(\S+)\s*([\])])", part)
        if m is None:
            if x == float(part):
                return True
            continue
        lo, hi = float(m.group(2)), float(m.group(3))
        above = x >= lo if m.group(1) == "[" else x > lo
        below = x <= hi if m.group(4) == "]" else x < hi
        if above and below:
            return True
    return False


def decode_payload(d: Dictionary, m: MessageDef, payload: bytes) -> dict[str, float | int]:
    """The fields of a payload whose length `m` accepts; `invalid_field` on an undefined
    enumerated value or an inconsistent count."""
    values: dict[str, float | int] = {}
    for f in m.fields:
        if f.offset + f.size <= len(payload):
            values[f.name] = f.read(payload)
    if m.repeat is not None:
        rep = m.repeat
        n = (len(payload) - rep["offset"]) // rep["stride"]
        if values.get(rep["count"]) != n or not 1 <= n <= rep["max"]:
            raise DecodeError("invalid_field", f"{m.name}: count {values.get(rep['count'])}, {n} entries")
        for i in range(n):
            for e in m.entries:
                values[f"{e.name}[{i}]"] = e.read(payload, rep["offset"] + i * rep["stride"])
    for f in m.fields:
        if f.range is not None and f.name in values and not _in_range(f.range, values[f.name]):
            raise DecodeError("invalid_field", f"{m.name}.{f.name} = {values[f.name]}")
    return values


def decode_frame(d: Dictionary, body: bytes) -> tuple[int, int, int, MessageDef, bytes]:
    """Checks a COBS-decoded frame in the ICD's order (section 2, checks 3 to 8)."""
    if len(body) < FRAME_OVERHEAD:
        raise DecodeError("too_short", f"{len(body)} bytes")
    crc = crc32c.crc32c(body[:-CRC_LEN])
    carried = struct.unpack_from("<I", body, len(body) - CRC_LEN)[0]
    if crc != carried:
        raise DecodeError("crc_errors", f"received {carried:#010x}, computed {crc:#010x}")
    version, ty, seq, n = HEADER.unpack_from(body)
    payload = body[HEADER.size : -CRC_LEN]
    if n != len(payload):
        raise DecodeError("length_mismatch", f"header {n}, {len(payload)} present")
    m = d.messages.get(ty)
    handshake = m is not None and m.name in ("Hello", "HelloAck")
    if version != d.protocol_version and not handshake:
        raise DecodeError("version_mismatch", f"protocol version {version}")
    if m is None:
        raise DecodeError("unknown_type", f"type {ty:#04x}")
    if not m.accepts_len(len(payload)):
        raise DecodeError("bad_length", f"{m.name}: {len(payload)} bytes")
    return version, ty, seq, m, payload


class FrameDecoder:
    """Streaming decoder: bytes in, frames (or their rejections) out, counted."""

    def __init__(self, d: Dictionary):
        self.d = d
        self.counters = Counters()
        self._buf = bytearray()
        self._overlong = False
        self._last_seq: int | None = None
        # Longest COBS-encoded frame: header, largest payload, CRC, one overhead byte.
        self.max_encoded = FRAME_OVERHEAD + d.max_payload + 1

    def push(self, data: bytes):
        """Yields a `Frame` or a `DecodeError` for each frame completed by `data`."""
        for b in data:
            if b != 0:
                if len(self._buf) >= self.max_encoded:
                    self._overlong = True
                else:
                    self._buf.append(b)
                continue
            chunk, overlong = bytes(self._buf), self._overlong
            self._buf.clear()
            self._overlong = False
            if overlong:
                self.counters.overlong += 1
                yield DecodeError("overlong", "frame longer than the largest message")
            elif chunk:
                yield self._frame(chunk)

    def _frame(self, chunk: bytes):
        c = self.counters
        try:
            try:
                body = cobs.decode(chunk)
            except cobs.DecodeError as e:
                raise DecodeError("cobs_errors", str(e)) from e
            version, ty, seq, m, payload = decode_frame(self.d, body)
            values = decode_payload(self.d, m, payload)
        except DecodeError as e:
            setattr(c, e.kind, getattr(c, e.kind) + 1)
            return e
        c.frames_ok += 1
        if version != self.d.protocol_version:
            c.handshake_version_mismatch += 1
        if self._last_seq is None or m.name in ("Hello", "HelloAck"):
            check = "first"
        elif seq == (self._last_seq + 1) & 0xFFFF:
            check = "in_order"
        elif seq == self._last_seq:
            check = "duplicate"
            c.seq_duplicates += 1
        else:
            check = "gap"
            c.seq_gaps += 1
        self._last_seq = seq
        return Frame(version, ty, m.name, seq, check, values)


def encode_frame(d: Dictionary, name: str, values: dict[str, float | int], seq: int = 0) -> bytes:
    """A wire frame (COBS, trailing delimiter) of message `name` with these field values;
    for tests and tools. Fields absent from `values` are written as 0."""
    m = d.by_name(name)
    payload = bytearray(m.payload)
    for f in m.fields:
        struct.pack_into(
            STRUCT[f.type],
            payload,
            f.offset,
            values.get(f.name, 0),
        )
    body = HEADER.pack(d.protocol_version, m.type, seq, len(payload)) + bytes(payload)
    body += struct.pack("<I", crc32c.crc32c(body))
    return cobs.encode(body) + b"\x00"
