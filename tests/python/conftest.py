"""Shared fixtures: the rprkin binary and recordings made with it."""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def rprkin_bin() -> Path:
    """The rprkin binary: $RPRKIN_BIN, else the debug or release build in target/."""
    candidates = [os.environ.get("RPRKIN_BIN"), ROOT / "target/debug/rprkin", ROOT / "target/release/rprkin"]
    for c in candidates:
        if c and Path(c).is_file():
            return Path(c)
    pytest.fail("no rprkin binary: run `cargo build` first or set RPRKIN_BIN")


def record(rprkin_bin: Path, out: Path, *args: str) -> Path:
    """Runs `rprkin animate ARGS --no-render --out OUT` and returns the MCAP it wrote."""
    proc = subprocess.run(
        [str(rprkin_bin), "animate", *args, "--no-render", "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    (mcap_file,) = out.glob("*.mcap")
    return mcap_file
