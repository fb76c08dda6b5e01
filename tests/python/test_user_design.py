"""`export --design my.toml -o My.fmu` for a user's own design (n = 3), and a bad design file."""

import pathlib
import subprocess

import numpy as np
from fmpy.validation import validate_fmu

from conftest import ROOT
from cosim import closed_loop

EXAMPLES = ROOT / "fmu" / "examples"


def export(cli, design, out):
    return subprocess.run([str(cli), "export", "--design", str(design), "-o", str(out)],
                          capture_output=True, text=True, cwd=ROOT)


def test_third_order_design_exports_validates_and_converges(cli, tmp_path):
    ctrl, plant = tmp_path / "My.fmu", tmp_path / "MyPlant.fmu"
    for design, out in [(EXAMPLES / "ThirdOrderFSMC.toml", ctrl), (EXAMPLES / "ThirdOrderPlant.toml", plant)]:
        r = export(cli, design, out)
        assert r.returncode == 0, r.stderr
        assert validate_fmu(str(out)) == []
    run = closed_loop(ctrl, plant, stop=10.0, step=1e-3)
    assert "FSMC.x[3]" not in run  # inputs are not recorded, outputs are
    x = np.sqrt(run["Plant.x[1]"] ** 2 + run["Plant.x[2]"] ** 2 + run["Plant.x[3]"] ** 2)
    t = run["time"]
    # x0 = (0.5, -0.5, 0.2), open loop unstable (eigenvalue 0.5); on the surface the slowest
    # zero is -0.22, so |x| decays like e^{-0.22 t}: from ~0.7 to below 0.1 by 10 s.
    assert x[0] > 0.7
    assert np.all(np.isfinite(x))
    assert x[t >= 9.0].max() < 0.1, x[t >= 9.0].max()


def test_bad_design_names_file_and_field_and_writes_nothing(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    text = (EXAMPLES / "ThirdOrderFSMC.toml").read_text().replace("C = [1.0, 1.5, 0.5]", "C = [1.0, 1.5, 0.0]")
    bad.write_text(text)
    out = tmp_path / "Bad.fmu"
    r = export(cli, bad, out)
    assert r.returncode != 0
    assert str(bad) in r.stderr and "controller.C" in r.stderr and "C*B" in r.stderr, r.stderr
    assert not out.exists()
    assert not list(tmp_path.glob("*.fmu*"))


def test_malformed_toml_names_the_line(cli, tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text('kind = "fsmc"\n[plant]\nA = [[1.0, 0.0]\n')
    r = export(cli, bad, tmp_path / "X.fmu")
    assert r.returncode != 0
    assert str(bad) in r.stderr and "line" in r.stderr, r.stderr
