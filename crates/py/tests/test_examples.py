"""Runs every script in examples/python as a user would (small sizes) and checks what it says."""

import pathlib
import subprocess
import sys

import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[3] / "examples/python"

CASES = {
    "workspace_histogram.py": (["20000"], "translational manipulability over 1000 samples"),
    "pick_and_place.py": (["{tmp}"], "tool within 1e-9 m of every via point"),
    "ik_multiprocessing.py": (["400", "2"], "of 400 poses solved in 2 processes"),
    "ik_dask.py": (["800", "200"], "of 800 poses solved in 4 Dask blocks"),
}


def test_every_example_is_tested():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_example_runs(name, tmp_path):
    args, expected = CASES[name]
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True, timeout=300, check=False
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert expected in proc.stdout, proc.stdout
    if name == "pick_and_place.py":
        assert (tmp_path / "pick_and_place.mcap").stat().st_size > 0
