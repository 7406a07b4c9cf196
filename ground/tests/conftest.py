"""Captures written by the real sim-host: the release binary when built, else the debug
one (`cargo build -p sim-host --bins`), or `$DSR_SIM_HOST`."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from dsr_ground import Dictionary

REPO = Path(__file__).resolve().parents[2]


def sim_host() -> Path:
    env = os.environ.get("DSR_SIM_HOST")
    candidates = [Path(env)] if env else []
    candidates += [REPO / "target/release/sim-host", REPO / "target/debug/sim-host"]
    for c in candidates:
        if c.is_file():
            return c
    pytest.fail(
        "no sim-host binary: build it (`cargo build -p sim-host --bins`) or set DSR_SIM_HOST",
        pytrace=False,
    )


def record(tmp: Path, *extra: str, duration: str = "1.6") -> tuple[Path, Path]:
    """Flies `duration` s of the mission (the motors start at 1.5 s) over the loopback link,
    recording it."""
    cap, out = tmp / "link.cap", tmp / "results"
    cmd = [
        str(sim_host()), "run", "--quiet", "--duration", duration, "--link", "loopback",
        "--record-link", str(cap), "--out", str(out), *extra,
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"{cmd}: {done.stderr[-2000:]}"
    (tmp / "stdout.txt").write_text(done.stdout + done.stderr)
    return cap, out


@pytest.fixture(scope="session")
def dictionary() -> Dictionary:
    # The repository's file, not an installed copy: the tests are of this checkout.
    return Dictionary.load(REPO / "dictionary/dsr.toml")


@pytest.fixture(scope="session")
def clean_capture(tmp_path_factory) -> tuple[Path, Path]:
    return record(tmp_path_factory.mktemp("clean"))


@pytest.fixture(scope="session")
def corrupt_capture(tmp_path_factory) -> tuple[Path, Path]:
    return record(tmp_path_factory.mktemp("corrupt"), "--inject", "corrupt=0.002,seed=3")
