"""Runs the README's real-robot example (the UR5 of example-robot-data, drawn
from its COLLADA meshes) as a user would, and checks that every mesh was found."""

import re
import subprocess
import sysconfig
from pathlib import Path

from conftest import ROOT


def test_the_readme_ur5_example_runs_and_finds_every_mesh(rprkin_bin, tmp_path):
    readme = (ROOT / "README.md").read_text()
    block = next(b for b in readme.split("```sh")[1:] if "ERD=" in b).split("```")[0]
    command = next(l for l in block.splitlines() if l.startswith("rprkin animate"))
    erd = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data/robots"
    args = [a.replace("$ERD", str(erd)) for a in command.split()[1:]]
    proc = subprocess.run(
        [str(rprkin_bin), *args, "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert "warning" not in proc.stderr, proc.stderr
    frames = sorted((tmp_path / "out/ur5_frames").glob("frame_*.png"))
    assert len(frames) == 2
    assert re.search(r"wrote .*ur5\.mcap", proc.stdout)
