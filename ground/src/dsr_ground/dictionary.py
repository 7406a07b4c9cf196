"""The dictionary (dictionary/dsr.toml): loading, its hash, field decoding."""

from __future__ import annotations

import os
import re
import struct
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import crc32c

# Little-endian struct codes of the dictionary's field types.
STRUCT = {"u8": "<B", "u16": "<H", "u32": "<I", "u64": "<Q", "f32": "<f", "f64": "<d"}


class DictionaryError(Exception):
    """The dictionary cannot be read, or does not describe what it must."""


@dataclass(frozen=True)
class Field:
    """One payload field."""

    name: str
    offset: int
    size: int
    type: str
    unit: str
    meaning: str
    enum: str | None
    bits: str | None
    #: Accepted values of an enumerated field the decoder checks (`invalid_field`).
    range: str | None

    def read(self, payload: bytes, base: int = 0) -> float | int:
        return struct.unpack_from(STRUCT[self.type], payload, base + self.offset)[0]


@dataclass(frozen=True)
class MessageDef:
    """A message type and its layout."""

    type: int
    name: str
    direction: str
    payload: int
    payload_min: int
    fields: tuple[Field, ...]
    repeat: dict | None
    entries: tuple[Field, ...]

    def accepts_len(self, n: int) -> bool:
        if self.repeat is not None:
            rep = self.repeat
            extra = n - rep["offset"]
            return (
                self.payload_min <= n <= self.payload
                and extra >= 0
                and extra % rep["stride"] == 0
            )
        return n in (self.payload_min, self.payload)

    @property
    def family(self) -> str:
        """The name without its precision suffix (the channels' `message`)."""
        return re.sub(r"F(32|64)$", "", self.name)


def _field(raw: dict) -> Field:
    ty = raw["type"]
    if ty not in STRUCT or struct.calcsize(STRUCT[ty]) != raw["size"]:
        raise DictionaryError(f"field {raw['name']}: type {ty} of size {raw['size']}")
    return Field(
        name=raw["name"],
        offset=raw["offset"],
        size=raw["size"],
        type=ty,
        unit=raw.get("unit", ""),
        meaning=raw["meaning"],
        enum=raw.get("enum"),
        bits=raw.get("bits"),
        range=raw.get("range"),
    )


def default_path() -> Path | None:
    """`$DSR_DICTIONARY`, else the copy installed with this package."""
    env = os.environ.get("DSR_DICTIONARY")
    if env:
        return Path(env)
    packaged = resources.files("dsr_ground").joinpath("dsr.toml")
    return Path(str(packaged)) if packaged.is_file() else None


class Dictionary:
    """The dictionary: messages by type code, enumerations, faults, channels, keys."""

    def __init__(self, source: bytes):
        try:
            raw = tomllib.loads(source.decode("utf-8"))
        except (UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
            raise DictionaryError(f"not a dictionary: {e}") from e
        self.source = source
        #: CRC-32C of the file's bytes: the hash Hello/HelloAck carry.
        self.hash = crc32c.crc32c(source)
        try:
            self.version = raw["dictionary"]["version"]
            self.protocol_version = raw["dictionary"]["protocol_version"]
            self.messages: dict[int, MessageDef] = {}
            for m in raw["messages"]:
                d = MessageDef(
                    type=m["type"],
                    name=m["name"],
                    direction=m["direction"],
                    payload=m["payload"],
                    payload_min=m.get("payload_min", m["payload"]),
                    fields=tuple(_field(f) for f in m["fields"]),
                    repeat=m.get("repeat"),
                    entries=tuple(_field(f) for f in m.get("entries", [])),
                )
                self.messages[d.type] = d
            self.codes = {
                t: {c["code"]: c["name"] for c in raw[t]}
                for t in ("commands", "modes", "stages", "nack_reasons")
            }
            self.bits = {
                "status_flags": {b["bit"]: b["name"] for b in raw["status_flags"]},
                "faults": {f["bit"]: f["name"] for f in raw["faults"]},
            }
            self.faults = raw["faults"]
            self.channels = raw["telemetry"]["channels"]
            self.config_keys = {k["id"]: k for k in raw["config_keys"] + raw["node_keys"]}
        except (KeyError, TypeError) as e:
            raise DictionaryError(f"dictionary lacks {e}") from e
        self.max_payload = max(m.payload for m in self.messages.values())

    @classmethod
    def load(cls, path: str | os.PathLike | None = None) -> Dictionary:
        p = Path(path) if path is not None else default_path()
        if p is None:
            raise DictionaryError("no dictionary: give --dictionary or set DSR_DICTIONARY")
        try:
            return cls(p.read_bytes())
        except OSError as e:
            raise DictionaryError(f"{p}: {e}") from e

    def by_name(self, name: str) -> MessageDef:
        for m in self.messages.values():
            if m.name == name:
                return m
        raise KeyError(name)

    def channel_fields(self, message: MessageDef) -> list[tuple[str, Field]]:
        """(channel name, field) of each channel this message carries."""
        out = []
        for c in self.channels:
            if c["message"] in (message.name, message.family):
                f = next((f for f in message.fields if f.name == c["field"]), None)
                if f is None:
                    raise DictionaryError(f"channel {c['name']}: no field {c['field']}")
                out.append((c["name"], f))
        return out

    def describe_bits(self, table: str, value: int) -> str:
        """`ENABLED|SATURATED` for a bit set; unknown bits as `bit14`."""
        names = self.bits[table]
        return "|".join(
            names.get(b, f"bit{b}") for b in range(32) if value >> b & 1
        )
