"""The hand-written stub matches the extension (mypy.stubtest)."""

import subprocess
import sys


def test_stubtest():
    proc = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "rprkin"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
