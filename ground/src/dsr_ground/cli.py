"""`dsr-ground`: decode a capture file or a live link with the dictionary."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .capture import CaptureError, read_capture
from .dictionary import Dictionary, DictionaryError
from .live import LinkError, run, serial_source, stdin_source, tcp_source
from .records import (
    DictionaryMismatch,
    FrameRecord,
    channels_table,
    decode_capture,
    table_csv,
    write_csvs,
    write_whole,
)

# Printed per step by `live` and `decode --print`.
SHOWN = ["step", "stage", "flags", "faults", "tau0", "tau1", "tau4", "e.th0", "e.yBt", "fe", "fd"]


def format_row(d: Dictionary, row: dict) -> str:
    parts = []
    for name in SHOWN:
        if name not in row:
            continue
        v = row[name]
        if name == "flags":
            v = d.describe_bits("status_flags", int(v)) or "-"
        elif name == "faults":
            v = d.describe_bits("faults", int(v)) or "-"
        elif name == "stage":
            v = d.codes["stages"].get(int(v), f"?{int(v)}")
        elif isinstance(v, float):
            v = f"{v:+.4g}"
        parts.append(f"{name}={v}")
    return " ".join(parts)


def plot(d: Dictionary, rows: list[dict], out: Path) -> None:
    """The channels by group against the step, one panel per group (matplotlib)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise SystemExit("plotting needs matplotlib: pip install 'dsr-ground[plot]'") from e
    groups: dict[str, list[str]] = {}
    for c in d.channels:
        if c["group"] not in ("status", "link"):
            groups.setdefault(c["group"], []).append(c["name"])
    groups = {g: n for g, n in groups.items() if any(x in r for r in rows for x in n)}
    fig, axes = plt.subplots(len(groups), 1, figsize=(9, 2.2 * len(groups)), sharex=True)
    axes = [axes] if len(groups) == 1 else axes
    steps = [r.get("step", i) for i, r in enumerate(rows)]
    for ax, (g, names) in zip(axes, groups.items()):
        for n in names:
            ax.plot(steps, [r.get(n, float("nan")) for r in rows], label=n, lw=0.8)
        ax.set_ylabel(g)
        ax.legend(fontsize=6, ncol=4, loc="upper right")
    axes[-1].set_xlabel("step k (1 ms)")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)


def cmd_info(d: Dictionary, _a) -> int:
    print(f"dictionary version {d.version}, protocol {d.protocol_version}, hash {d.hash:#010x}")
    print(f"{len(d.messages)} messages, {len(d.channels)} channels, {len(d.config_keys)} keys")
    return 0


def cmd_decode(d: Dictionary, a) -> int:
    cap = read_capture(a.capture)
    decoded = decode_capture(d, cap, check=not a.any_dictionary)
    for name, c in zip(("host -> controller", "controller -> host"), decoded.counters):
        rej = {k: v for k, v in c.as_dict().items() if v and k in c.REJECTIONS}
        print(f"{name}: {c.frames_ok} frames, {c.rejected()} rejected {rej or ''}".rstrip())
    counts: dict[str, int] = {}
    for r in decoded.frames:
        counts[r.frame.name] = counts.get(r.frame.name, 0) + 1
    print("frames: " + ", ".join(f"{n} {k}" for n, k in counts.items()))
    if decoded.truncated:
        print("capture truncated: the records before the cut were decoded", file=sys.stderr)
    if a.csv:
        for p in write_csvs(d, decoded, Path(a.csv)):
            print(f"wrote {p}")
    names, rows = channels_table(d, decoded.frames)
    if a.print:
        for row in rows[:: a.every]:
            print(format_row(d, row))
    if a.plot:
        plot(d, rows, Path(a.plot))
        print(f"wrote {a.plot}")
    return 0


def cmd_live(d: Dictionary, a) -> int:
    if a.tcp:
        source = tcp_source(a.tcp, a.idle_timeout)
    elif a.serial:
        source = serial_source(a.serial, a.baud, a.idle_timeout)
    else:
        source = stdin_source()
    rows: dict[int, dict] = {}
    chans = {m.type: d.channel_fields(m) for m in d.messages.values()}
    shown = [0]

    def on_frame(r: FrameRecord) -> None:
        m = d.messages[r.frame.type]
        k = r.frame.values.get("k")
        if k is None or not chans[m.type]:
            return
        row = rows.setdefault(int(k), {})
        row.update({c: r.frame.values[f.name] for c, f in chans[m.type]})
        if m.family == "ActuatorCommand":
            if shown[0] % a.every == 0:
                print(format_row(d, row), flush=True)
            shown[0] += 1

    def on_error(e) -> None:
        print(f"rejected: {e}", file=sys.stderr)

    dec = run(d, source, on_frame, on_error, a.frames, a.duration)
    c = dec.counters
    print(f"{c.frames_ok} frames, {c.rejected()} rejected", file=sys.stderr)
    ordered = [rows[k] for k in sorted(rows)]
    if a.csv:
        names = [ch["name"] for ch in d.channels]
        write_whole(Path(a.csv), table_csv(names, ordered))
    if a.plot:
        plot(d, ordered, Path(a.plot))
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="dsr-ground", description=__doc__)
    p.add_argument("--dictionary", help="dictionary file (default: the installed dsr.toml)")
    sub = p.add_subparsers(dest="cmd", required=True)
    sub.add_parser("info", help="the dictionary's version and hash")
    dec = sub.add_parser("decode", help="decode a capture file (sim-host run --record-link)")
    dec.add_argument("capture")
    dec.add_argument("--csv", metavar="DIR", help="write channels.csv and <Message>.csv there")
    dec.add_argument("--print", action="store_true", help="print the channels per step")
    dec.add_argument("--every", type=int, default=100, help="print every N-th step (100)")
    dec.add_argument("--plot", metavar="PNG", help="plot the channels (needs matplotlib)")
    dec.add_argument(
        "--any-dictionary", action="store_true", help="decode even if the peers' hash differs"
    )
    live = sub.add_parser("live", help="decode controller -> host bytes as they arrive")
    src = live.add_mutually_exclusive_group()
    src.add_argument("--tcp", metavar="HOST:PORT", help="connect and read")
    src.add_argument("--serial", metavar="DEV", help="a serial port (needs pyserial)")
    live.add_argument("--baud", type=int, default=2_000_000)
    live.add_argument("--idle-timeout", type=float, default=5.0, help="stop after S s of silence")
    live.add_argument("--frames", type=int, help="stop after N frames")
    live.add_argument("--duration", type=float, help="stop after S s")
    live.add_argument("--every", type=int, default=100, help="print every N-th step (100)")
    live.add_argument("--csv", metavar="FILE", help="write the channels per step")
    live.add_argument("--plot", metavar="PNG", help="plot the channels (needs matplotlib)")
    return p


def main(argv: list[str] | None = None) -> int:
    a = parser().parse_args(argv)
    if getattr(a, "every", 1) < 1:
        print("dsr-ground: --every must be >= 1", file=sys.stderr)
        return 2
    try:
        d = Dictionary.load(a.dictionary)
        return {"info": cmd_info, "decode": cmd_decode, "live": cmd_live}[a.cmd](d, a)
    except (DictionaryError, CaptureError, LinkError, DictionaryMismatch, OSError) as e:
        print(f"dsr-ground: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
