"""Records: decoded frames with their time and direction, the dictionary check, CSV."""

from __future__ import annotations

import csv
import io
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from .capture import DIRECTIONS, Capture
from .dictionary import Dictionary
from .wire import Counters, DecodeError, Frame, FrameDecoder


class DictionaryMismatch(Exception):
    """The link was recorded between peers of another dictionary: its fields would be
    decoded with the wrong layout."""

    def __init__(self, ours: int, theirs: int, who: str):
        super().__init__(
            f"the {who}'s dictionary {theirs:#010x} differs from this decoder's {ours:#010x} "
            "(dictionary/dsr.toml); give the matching --dictionary"
        )
        self.ours, self.theirs, self.who = ours, theirs, who


@dataclass(frozen=True)
class FrameRecord:
    """A frame as recorded: when, which way, what."""

    timestamp_ns: int
    direction: int
    frame: Frame


@dataclass
class Decoded:
    """Everything a capture held, per direction."""

    frames: list[FrameRecord]
    errors: list[tuple[int, int, DecodeError]]  # (timestamp, direction, error)
    counters: tuple[Counters, Counters]
    truncated: bool


def check_dictionary(d: Dictionary, frame: Frame) -> None:
    """A Hello/HelloAck of another dictionary stops the decoding (DictionaryMismatch)."""
    if frame.name in ("Hello", "HelloAck") and frame.version == d.protocol_version:
        theirs = frame.values.get("dictionary")
        if theirs is not None and theirs != d.hash:
            who = "host" if frame.name == "Hello" else "controller"
            raise DictionaryMismatch(d.hash, int(theirs), who)


def decode_capture(d: Dictionary, cap: Capture, check: bool = True) -> Decoded:
    """Replays a capture through one decoder per direction, as the two ends did."""
    decoders = (FrameDecoder(d), FrameDecoder(d))
    frames, errors = [], []
    for rec in cap.records:
        for out in decoders[rec.direction].push(rec.data):
            if isinstance(out, DecodeError):
                errors.append((rec.timestamp_ns, rec.direction, out))
                continue
            if check:
                check_dictionary(d, out)
            frames.append(FrameRecord(rec.timestamp_ns, rec.direction, out))
    return Decoded(frames, errors, (decoders[0].counters, decoders[1].counters), cap.truncated)


def write_whole(path: Path, text: str) -> None:
    """Written whole or not at all: a temporary file renamed over the target."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def frames_csv(d: Dictionary, frames: list[FrameRecord], message: str) -> str:
    """One row per frame of `message`: time, direction, seq, then its fields in layout order."""
    m = d.by_name(message)
    rows = [f for f in frames if f.frame.name == message]
    names = [f.name for f in m.fields]
    extra = sorted(
        {k for r in rows for k in r.frame.values if k not in names},
        key=lambda k: (int(k.rsplit("[", 1)[1].rstrip("]")), k) if "[" in k else (0, k),
    )
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["timestamp_ns", "direction", "seq", *names, *extra])
    for r in rows:
        v = r.frame.values
        w.writerow(
            [r.timestamp_ns, DIRECTIONS[r.direction], r.frame.seq]
            + [repr(v[n]) if isinstance(v.get(n), float) else v.get(n, "") for n in names + extra]
        )
    return out.getvalue()


def channels_table(d: Dictionary, frames: list[FrameRecord]) -> tuple[list[str], list[dict]]:
    """The telemetry channels, one row per step `k`: the controller -> host frames of a
    step merged (ActuatorCommand, Telemetry); Heartbeat channels carried forward."""
    names = [c["name"] for c in d.channels]
    by_k: dict[int, dict] = {}
    link: dict = {}
    for r in frames:
        if r.direction != 1:
            continue
        m = d.by_name(r.frame.name)
        chans = d.channel_fields(m)
        if not chans:
            continue
        values = {c: r.frame.values[f.name] for c, f in chans}
        k = r.frame.values.get("k")
        if k is None:
            link.update(values)
            continue
        row = by_k.setdefault(int(k), {})
        row.update(link)
        row.update(values)
    return names, [by_k[k] for k in sorted(by_k)]


def channels_csv(d: Dictionary, frames: list[FrameRecord]) -> str:
    return table_csv(*channels_table(d, frames))


def table_csv(names: list[str], rows: list[dict]) -> str:
    """Rows of channel values as CSV (floats as their shortest exact repr)."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(names)
    for row in rows:
        w.writerow([repr(row[n]) if isinstance(row.get(n), float) else row.get(n, "") for n in names])
    return out.getvalue()


def write_csvs(d: Dictionary, decoded: Decoded, folder: Path) -> list[Path]:
    """`channels.csv` and one `<Message>.csv` per message type present, each written whole."""
    written = []
    present = {r.frame.name for r in decoded.frames}
    for m in d.messages.values():
        if m.name in present:
            p = folder / f"{m.name}.csv"
            write_whole(p, frames_csv(d, decoded.frames, m.name))
            written.append(p)
    p = folder / "channels.csv"
    write_whole(p, channels_csv(d, decoded.frames))
    written.append(p)
    return written
