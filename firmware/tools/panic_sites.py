#!/usr/bin/env python3
"""Lists the reachable panic paths of a firmware ELF, attributed to project source.

    tools/panic_sites.py ELF [--root REPO] [--allow FILE]

Every call into core's panic entry points (`core::panicking::*`, `unwrap_failed`,
`expect_failed`, `core::slice::index::*`) that survived optimization is a panic path the
no-panic link proof refuses. For each, the inlined call chain at the call site (from the
line tables) is searched for the innermost frame in the repository; if there is none (the
site is in an outlined library function), the callers of that function are followed, up to
a few levels. Output, one line per site: `KEY | chain`, where KEY = `path function` of the
project frame that owns the site (stable across line edits).

With --allow, exits 1 if any KEY is not listed in FILE (one KEY per line, # comments), so
a CI step can refuse *new* panic paths while known ones await a fix upstream.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
from bisect import bisect_right

PANIC = re.compile(
    r"<(core::panicking::[a-z_]+|core::option::unwrap_failed|core::result::unwrap_failed|"
    r"core::option::expect_failed|core::slice::index::[a-z_]+)>")
CALL = re.compile(r"^\s*([0-9a-f]+):\s+b(?:l|\.w)?\s+0x([0-9a-f]+) <")


def tool(*names):
    for n in names:
        p = shutil.which(n)
        if p:
            return p
    sys.exit(f"none of {names} found")


def strip_generics(fn: str) -> str:
    """`<a::B<f64> as c::D>::f::<T>` -> `a::B::f`: generic arguments and trait casts
    removed."""
    out, depth, qualified = [], 0, []
    i = 0
    while i < len(fn):
        ch = fn[i]
        if ch == "<":
            # A `<` at the start of a path segment opens a qualified path `<T as Trait>`:
            # keep T. Any other `<` opens generic arguments: drop them.
            if i == 0 or fn[i - 1] in " (&,":
                qualified.append(depth)
                out.append("")
            else:
                depth += 1
        elif ch == ">":
            if qualified and qualified[-1] == depth:
                qualified.pop()
                out.append("\x00")
            else:
                depth -= 1
        elif depth == 0:
            out.append(ch)
        i += 1
    s = "".join(out)
    s = re.sub(r" as [^\x00]*\x00", "", s).replace("\x00", "")
    return s.replace("::::", "::").replace("{closure#0}", "{closure}")


def short(fn: str) -> str:
    """The type and function of a path: `a::b::Type::f`."""
    parts = [p for p in strip_generics(fn).split("::") if p]
    return "::".join(parts[-2:]) if len(parts) >= 2 else "::".join(parts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("elf")
    ap.add_argument("--root", default=os.path.abspath(os.path.join(os.path.dirname(__file__), "../..")))
    ap.add_argument("--allow")
    a = ap.parse_args()
    root = os.path.realpath(a.root) + "/"
    objdump = tool("llvm-objdump", "llvm-objdump-22", "llvm-objdump-19", "llvm-objdump-14")
    a2l = tool("llvm-addr2line", "llvm-addr2line-22", "llvm-addr2line-19", "llvm-addr2line-14")
    nm = tool("llvm-nm", "llvm-nm-22", "llvm-nm-19", "llvm-nm-14")

    dis = subprocess.run([objdump, "-d", "--demangle", "--no-show-raw-insn", a.elf],
                         capture_output=True, text=True, check=True).stdout
    calls = []  # (site, target, is_panic)
    for line in dis.splitlines():
        m = CALL.match(line)
        if m:
            calls.append((int(m.group(1), 16), int(m.group(2), 16), bool(PANIC.search(line))))
    syms = []
    for line in subprocess.run([nm, "-n", a.elf], capture_output=True, text=True).stdout.splitlines():
        f = line.split()
        if len(f) == 3 and f[1] in "tT" and not f[2].startswith("$"):
            syms.append(int(f[0], 16) & ~1)
    syms.sort()

    def func_start(addr):
        i = bisect_right(syms, addr) - 1
        return syms[i] if i >= 0 else None

    def chain(addr):
        out = subprocess.run([a2l, "-f", "-i", "-C", "-e", a.elf, hex(addr)],
                             capture_output=True, text=True).stdout.splitlines()
        frames = []
        for fn, loc in zip(out[0::2], out[1::2]):
            path = loc.rsplit(":", 1)[0] if ":" in loc else loc
            path = os.path.realpath(path) if path.startswith("/") else path
            frames.append((fn, path, loc.rsplit(":", 1)[-1]))
        return frames

    crates = {"controller": "controller", "hil_protocol": "hil-protocol", "firmware": "firmware"}

    def own(frames):
        for fn, path, line in frames:
            # Line 0: an outlined library function that merely carries a project file name.
            if path.startswith(root) and line not in ("0", "?"):
                return path[len(root):], fn, line
        # No line information left (merged code): the innermost project function by name.
        for fn, _, _ in frames:
            name = fn.lstrip("<")
            for crate, folder in crates.items():
                if name.startswith(crate + "::"):
                    return folder, fn, "?"
        return None

    sites = [s for s, _, p in calls if p]
    keys, bad = [], []
    for site in sites:
        frames = chain(site)
        if all(fn.startswith("core::") or "/library/core/" in path for fn, path, _ in frames):
            continue  # core's own panic wrappers: reached only through the other sites
        owner, via = own(frames), []
        todo, seen = [site], set()
        depth = 0
        while owner is None and todo and depth < 4:
            depth += 1
            nxt = []
            for s in todo:
                start = func_start(s)
                if start is None or start in seen:
                    continue
                seen.add(start)
                for c, t, _ in calls:
                    if t == start:
                        f = chain(c)
                        o = own(f)
                        if o:
                            owner, via = o, f
                            break
                        nxt.append(c)
                if owner:
                    break
            todo = nxt
        lib = [fn for fn, path, _ in frames if not fn.startswith("core::")]
        inner = lib[0] if lib else (frames[0][0] if frames else "?")
        if owner:
            path, fn, line = owner
            key = f"{path} {short(fn)}"
            desc = f"{path}:{line} {short(fn)} -> {short(inner)}"
        else:
            key = f"(library) {short(inner)}"
            desc = key
        keys.append(key)
        print(f"{key} | {desc}")
    if a.allow:
        allowed = set()
        with open(a.allow) as f:
            for line in f:
                line = line.split("#", 1)[0].strip()
                if line:
                    allowed.add(line)
        bad = sorted({k for k in keys if k not in allowed})
        for k in bad:
            print(f"NOT ALLOWED: {k}", file=sys.stderr)
        sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
