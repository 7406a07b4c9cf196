#!/usr/bin/env python3
"""Writes target/stepcost/summary.json from the outputs of .ci/firmware.sh.

    python3 tools/summary.py OUT_DIR SUMMARY.json BUILD...

Per build (m4f-f64, m4f-f32, m7-f64, m7-f32) and law (ppc, pd): instructions per step
(min / median / max) of every category of the step-cost harness (QEMU -icount shift=0,
resolution 40 instructions), the worst step, the estimated cycles (low / high: the worst
step's instructions times the law's cycles per instruction from its own executed
instruction mix, tools/profile.py on profile-BUILD-LAW; the build's mix over both laws
when there is no per-law profile; "not evaluated" when the profile did not run), the peak stack
of step() and the flash and static RAM of the ELFs (llvm-size).
"""
import json
import os
import re
import sys

# Issue 10's budgets (worst step over both laws and every category). Instructions and stack
# fail CI when exceeded; the estimated cycles are reported against their budget (a model
# with bounds, not a measurement: a warning, not a failure).
BUDGETS = {
    "m4f-f32": {"instructions": 14_000, "stack_bytes": 2_048, "cycles_high": 16_800},
    "m7-f64": {"instructions": 24_000, "stack_bytes": 4_096},
}

# Categories of the flight input (`step_flight`: the navigation, then the laws), issue 18.
# Their worst is reported apart, against the same budgets: the stack fails CI as for every
# step; instructions and cycles are an open acceptance point of issue 18 (measured and
# reported, docs/PERFORMANCE.md), so over budget they warn instead of failing.
FLIGHT_INPUT = {"flight"}

CORE = {"m4f": ("cortex-m4", "mps2-an386", 168e6), "m7": ("cortex-m7", "mps2-an500", 480e6)}


def sizes(out):
    res = {}
    path = os.path.join(out, "size.txt")
    if not os.path.exists(path):
        return res
    for line in open(path):
        p = line.split()
        if len(p) >= 6 and p[0].isdigit():
            res[os.path.basename(p[5])] = {"flash_bytes": int(p[0]) + int(p[1]),
                                           "static_ram_bytes": int(p[1]) + int(p[2])}
    return res


def profile(out, name):
    """The profile `profile-NAME.json` (tools/profile.py) with its cycles per instruction."""
    path = os.path.join(out, f"profile-{name}.json")
    if not os.path.exists(path):
        return None
    prof = json.load(open(path))
    n = prof["instructions_per_step"]
    prof["cpi"] = {"low": prof["cycles_low"] / n, "high": prof["cycles_high"] / n}
    return prof


def main():
    out, dest, builds = sys.argv[1], sys.argv[2], sys.argv[3:]
    size = sizes(out)
    summary = {
        "method": "QEMU 7.2 system emulation, -icount shift=0 (1 instruction = 1 ns, SysTick "
                  "at 25 MHz: resolution 40 instructions); cycles = instructions x CPI from "
                  "the executed instruction mix (tools/insn-profile TCG plugin, tools/profile.py "
                  "cycle model: Cortex-M4 TRM timings; low: zero wait states; high: flash at "
                  "168 MHz with 5 wait states)",
        "period_s": 1e-3,
        "builds": {},
    }
    ok = True
    for b in builds:
        family, scalar = b.split("-")
        cpu, machine, hz = CORE[family]
        entry = {"core": cpu, "qemu_machine": machine, "scalar": scalar, "clock_hz": hz,
                 "firmware": size.get(f"firmware-{b}.elf"), "stepcost": size.get(f"stepcost-{b}.elf"),
                 "laws": {}}
        prof = profile(out, b)
        cpi = prof and prof["cpi"]
        if prof:
            entry["instruction_mix_per_step"] = prof["classes"]
            entry["profile_top_functions"] = prof["functions"]
        entry["cycles_per_instruction"] = cpi
        # Each law's cycles from its own instruction mix (profile-BUILD-LAW.json), else
        # from the build's mix over both laws.
        law_cpi = {}
        txt = os.path.join(out, f"stepcost-{b}.txt")
        lines = open(txt).read().splitlines() if os.path.exists(txt) else []
        for line in lines:
            m = re.search(r"STEPCOST scalar=\S+ law=(\w+) category=(\S+) n=(\d+) min=(\d+) "
                          r"median=(\d+) max=(\d+) stack=(\d+)(\S*) faults=(\S+) saturated=(\d+)", line)
            if not m:
                continue
            law, cat = m.group(1), m.group(2)
            if law not in law_cpi:
                own = profile(out, f"{b}-{law}")
                law_cpi[law] = own["cpi"] if own else cpi
            lw = entry["laws"].setdefault(law, {"categories": {}, "worst_instructions": 0,
                                                "peak_stack_bytes": 0,
                                                "flight_input_worst_instructions": None})
            lw["cycles_per_instruction"] = law_cpi[law]
            cpi_law = law_cpi[law]
            c = {"n": int(m.group(3)), "min": int(m.group(4)), "median": int(m.group(5)),
                 "max": int(m.group(6)), "stack_bytes": int(m.group(7)),
                 "faults": m.group(9), "saturated_steps": int(m.group(10))}
            if cpi_law:
                c["cycles_max_low"] = round(c["max"] * cpi_law["low"])
                c["cycles_max_high"] = round(c["max"] * cpi_law["high"])
            lw["categories"][cat] = c
            lw["peak_stack_bytes"] = max(lw["peak_stack_bytes"], c["stack_bytes"])
            if cat in FLIGHT_INPUT:
                lw["flight_input_worst_instructions"] = max(
                    lw["flight_input_worst_instructions"] or 0, c["max"])
            else:
                lw["worst_instructions"] = max(lw["worst_instructions"], c["max"])
        for law, lw in entry["laws"].items():
            w = lw["worst_instructions"]
            cpi_law = lw["cycles_per_instruction"]
            if cpi_law:
                lo, hi = w * cpi_law["low"], w * cpi_law["high"]
                lw["estimated_cycles"] = {"low": round(lo), "high": round(hi)}
                lw["share_of_period"] = {"low": lo / hz / 1e-3, "high": hi / hz / 1e-3}
            else:
                lw["estimated_cycles"] = "not evaluated"
            f = lw["flight_input_worst_instructions"]
            if cpi_law and f is not None:
                lw["flight_input_estimated_cycles"] = {"low": round(f * cpi_law["low"]),
                                                       "high": round(f * cpi_law["high"])}
            else:
                lw["flight_input_estimated_cycles"] = "not evaluated"
        if not entry["laws"]:
            ok = False
        summary["builds"][b] = entry
    summary["budgets"] = BUDGETS
    os.makedirs(os.path.dirname(dest) or ".", exist_ok=True)
    json.dump(summary, open(dest, "w"), indent=1)
    print(f"wrote {dest}")
    for b, e in summary["builds"].items():
        for law, lw in e["laws"].items():
            print(f"  {b:8s} {law:3s} worst {lw['worst_instructions']:>9,} instructions, "
                  f"cycles {lw['estimated_cycles']}, stack {lw['peak_stack_bytes']} B")
            f = lw["flight_input_worst_instructions"]
            if f is not None:
                print(f"  {b:8s} {law:3s} flight input (navigation) worst {f:>9,} instructions, "
                      f"cycles {lw['flight_input_estimated_cycles']}")
    for b, budget in BUDGETS.items():
        e = summary["builds"].get(b)
        if not e:
            continue
        for law, lw in e["laws"].items():
            checks = [("instructions", lw["worst_instructions"], True),
                      ("stack_bytes", lw["peak_stack_bytes"], True)]
            if isinstance(lw["estimated_cycles"], dict):
                checks.append(("cycles_high", lw["estimated_cycles"]["high"], False))
            f = lw["flight_input_worst_instructions"]
            if f is not None:
                checks.append(("instructions", f, False, "flight input "))
                if isinstance(lw["flight_input_estimated_cycles"], dict):
                    checks.append(("cycles_high", lw["flight_input_estimated_cycles"]["high"],
                                   False, "flight input "))
            for what, value, hard, *label in checks:
                if what not in budget:
                    continue
                within = value <= budget[what]
                verdict = "within" if within else ("OVER (FAIL)" if hard else "OVER (warning)")
                name = label[0] if label else ""
                print(f"  budget {b} {law} {name}{what}: {value:,} <= {budget[what]:,}: {verdict}")
                if hard and not within:
                    ok = False
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
