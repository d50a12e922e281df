"""The minimal host of docs/interfaces.md runs as written: its one Python block, with
fmpy alone, on the plant FMU built from the current sources."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "interfaces.md"


def host_example() -> str:
    """The page's one ```python block."""
    blocks = re.findall(r"^```python\n(.*?)^```$", PAGE.read_text(), re.M | re.S)
    assert len(blocks) == 1, f"{PAGE}: expected one python block, found {len(blocks)}"
    return blocks[0]


def test_the_minimal_host_tracks_the_reference(plant_fmu_path: Path, tmp_path: Path) -> None:
    """Run from a folder whose fmus/EhssPlant.fmu is the fresh build, in a process of its
    own (-I: the script sees no PYTHONPATH and no user site, only the venv's fmpy):
    x rises from the FMU's x0 = 35 mm towards the 45 mm reference, ten lines, the last
    within 0.1 mm of it."""
    (tmp_path / "fmus").mkdir()
    (tmp_path / "fmus" / "EhssPlant.fmu").symlink_to(plant_fmu_path)
    script = tmp_path / "host.py"
    script.write_text(host_example())
    proc = subprocess.run([sys.executable, "-I", str(script)], cwd=tmp_path,
                          capture_output=True, text=True, check=False, timeout=300)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 10, proc.stdout
    xs = [float(re.fullmatch(r"t = \d\.\d s  x = (\d+\.\d{3}) mm", line).group(1))
          for line in lines]
    assert all(35.0 < a < b for a, b in zip(xs, xs[1:], strict=False)), xs
    assert abs(xs[-1] - 45.0) < 0.1, xs
