#!/usr/bin/env python3
"""Extracts the step-cost harness's nominal input windows from a sim-host trace.csv.

    sim-host run --out /tmp/fwtrace            # the default mission, PPC, closed loop
    python3 tools/mission_table.py /tmp/fwtrace/trace.csv data/mission.bin
    python3 tools/mission_table.py --all /tmp/fwtrace/trace.csv /tmp/mission-all.bin

Writes, for each window of WINDOWS (must match `WINDOWS` in src/bin/stepcost.rs), one
row per 1 ms step of 19 little-endian f32: q[9], qd[9], fe. Time is not stored: the
harness rebuilds it as start + k * dt, so the windows stay strictly increasing.
With --all: every row of the trace (the whole mission, row k at t = k * 1 ms), for the
C flight loop (controller-ffi/c/dsr_flight_loop --layout all).
"""
import csv
import struct
import sys

# (first step index = t / 1 ms, number of steps): enable and funnel convergence (stage 1),
# force onset at 10 s (stage 2), the stage 2 -> 3 switch at 15 s, the end of the mission.
WINDOWS = [(1450, 1500), (9900, 500), (14900, 500), (24500, 500)]
COLS = ["x0", "y0", "th0", "th1", "th2", "th3", "th4", "th5", "th6",
        "dx0", "dy0", "dth0", "dth1", "dth2", "dth3", "dth4", "dth5", "dth6", "Fe"]


def main(src: str, dst: str, everything: bool = False) -> None:
    with open(src, newline="") as f:
        rows = list(csv.DictReader(f))
    out = bytearray()
    for start, n in [(0, len(rows))] if everything else WINDOWS:
        if len(rows) < start + n:
            raise SystemExit(f"trace too short for window {start}+{n}")
        if abs(float(rows[start]["t"]) - start * 1e-3) > 1e-9:
            raise SystemExit("trace is not one row per 1 ms step")
        for r in rows[start:start + n]:
            out += struct.pack("<19f", *(float(r[c]) for c in COLS))
    with open(dst, "wb") as f:
        f.write(out)
    print(f"wrote {dst}: {len(out)} bytes, {len(out) // 76} steps")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--all"]
    main(args[0], args[1], everything="--all" in sys.argv[1:])
