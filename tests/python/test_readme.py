"""The README's fmpy snippet runs as written and does what it says."""

import re
import subprocess
import sys

from conftest import ROOT


def test_fmpy_snippet_runs(fmu_dir):
    readme = (ROOT / "README.md").read_text()
    section = readme.split("### In fmpy", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    x = [float(v) for v in re.findall(r"[-+0-9.e]+", r.stdout.split("=", 1)[1])]
    assert len(x) == 2 and max(abs(v) for v in x) < 0.01, r.stdout
