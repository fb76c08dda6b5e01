"""The controller FMU's `law` enumeration seen from fmpy (an independent FMI host), and the
CLI's regression comparison (cosim --reference)."""

import math
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from cosim import Slave

LAWS = {"fsmc": 1, "smc": 2, "boundary_layer": 3, "super_twisting": 4, "implicit_fsmc": 5,
        "implicit_super_twisting": 6}


def test_law_is_an_enumeration_in_type_definitions(fmu_dir):
    md = read_model_description(str(fmu_dir / "FSMC.fmu"))
    types = {t.name: t for t in md.typeDefinitions}
    assert "Law" in types
    assert {i.name: int(i.value) for i in types["Law"].items} == LAWS
    law = next(v for v in md.modelVariables if v.name == "law")
    assert law.type == "Enumeration"
    assert law.declaredType.name == "Law"
    assert law.causality == "parameter" and law.variability == "fixed"
    assert int(law.start) == 1
    defaults = {v.name: float(v.start) for v in md.modelVariables if v.name in ("k", "delta_c", "phi", "sta_L")}
    assert defaults == {"k": 2.0, "delta_c": 1.5, "phi": 0.05, "sta_L": 5.0}
    assert validate_fmu(str(fmu_dir / "FSMC.fmu")) == []


def test_u_declares_feedthrough_from_x(fmu_dir):
    # Worst case over the laws: under smc, boundary_layer and super_twisting u depends on x.
    md = read_model_description(str(fmu_dir / "FSMC.fmu"))
    u = next(o for o in md.outputs if o.variable.name == "u")
    names = {v.name for v in u.dependencies}
    assert {"x[1]", "x[2]"} <= names


def _one_sample(fmu_dir, law, x, steps=1, h=1e-3, parameters=None):
    ctrl = Slave(fmu_dir / "FSMC.fmu", "C")
    ctrl.fmu.instantiate()
    ctrl.fmu.setupExperiment(startTime=0.0)
    ctrl.fmu.setInteger([ctrl.vr["law"]], [law])
    for name, value in (parameters or {}).items():
        ctrl.fmu.setReal([ctrl.vr[name]], [value])
    ctrl.fmu.enterInitializationMode()
    ctrl.fmu.exitInitializationMode()
    assert ctrl.fmu.getInteger([ctrl.vr["law"]]) == [law]
    out = []
    for k in range(steps):
        ctrl.fmu.setReal([ctrl.vr["x[1]"], ctrl.vr["x[2]"]], list(x))
        out.append(dict(zip(ctrl.outputs, ctrl.get(ctrl.outputs))))
        ctrl.fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
    ctrl.close()
    return out


def test_static_laws_compute_u_from_x_in_fmpy(fmu_dir):
    x = (0.3, -0.1)
    s, cax = x[0] + x[1], 3 * x[0]
    smc = _one_sample(fmu_dir, LAWS["smc"], x)[0]
    assert smc["u"] == pytest.approx(-(cax + 2 * s + 1.5 * np.sign(s)), abs=1e-12)
    assert smc["sigma_hat"] == pytest.approx(s, abs=1e-15)
    assert smc["d_hat"] == 0.0
    bl = _one_sample(fmu_dir, LAWS["boundary_layer"], x, parameters={"phi": 0.5})[0]
    assert bl["u"] == pytest.approx(-(cax + 2 * s + 1.5 * s / 0.5), abs=1e-12)
    sta = _one_sample(fmu_dir, LAWS["super_twisting"], x, steps=2)
    k1, k2 = 1.5 * math.sqrt(5), 1.1 * 5
    assert sta[0]["u"] == pytest.approx(-cax - 2 * s - k1 * math.sqrt(s), abs=1e-12)
    # w = -k2 * h after one sample with s > 0; omega is the backward difference of u.
    assert sta[1]["u"] - sta[0]["u"] == pytest.approx(-k2 * 1e-3, abs=1e-12)
    assert sta[1]["omega"] == pytest.approx(-k2, rel=1e-9)
    # No output is ever NaN.
    for row in [smc, bl] + sta:
        assert all(math.isfinite(v) for v in row.values())


def test_an_unknown_law_is_refused(fmu_dir):
    # fmi2SetInteger itself refuses a value that is not an item of Law.
    ctrl = Slave(fmu_dir / "FSMC.fmu", "C")
    ctrl.fmu.instantiate()
    ctrl.fmu.setupExperiment(startTime=0.0)
    with pytest.raises(Exception, match="fmi2SetInteger"):
        ctrl.fmu.setInteger([ctrl.vr["law"]], [7])
    ctrl.fmu.freeInstance()


def _cosim(cli, fmu_dir, out, *extra):
    return subprocess.run(
        [str(cli), "cosim", str(fmu_dir / "FSMC.fmu"), str(fmu_dir / "Plant.fmu"),
         "--stop", "1", "--no-plot", "--out", str(out), *extra],
        capture_output=True, text=True)


def test_cosim_param_takes_law_item_names(cli, fmu_dir, tmp_path):
    # An item of Law by name is the same run as its value; an unknown name is refused with the
    # FMU file, the variable and the items, before anything is written.
    runs = {}
    for name, value in [("by_value", "FSMC.law=3"), ("by_name", "FSMC.law=boundary_layer"),
                        ("default", "FSMC.law=fsmc")]:
        out = tmp_path / f"{name}.csv"
        r = _cosim(cli, fmu_dir, out, "--param", value)
        assert r.returncode == 0, r.stderr
        runs[name] = out.read_bytes()
    assert runs["by_name"] == runs["by_value"]
    assert runs["by_name"] != runs["default"]
    bad = _cosim(cli, fmu_dir, tmp_path / "bad.csv", "--param", "FSMC.law=foo")
    assert bad.returncode != 0
    assert f"--param FSMC.law=foo: {fmu_dir / 'FSMC.fmu'}" in bad.stderr, bad.stderr
    assert 'variable "law"' in bad.stderr, bad.stderr
    assert ('"foo" is not an item of Law (fsmc = 1, smc = 2, boundary_layer = 3, '
            'super_twisting = 4, implicit_fsmc = 5, implicit_super_twisting = 6)') in bad.stderr, bad.stderr
    assert not (tmp_path / "bad.csv").exists()
    # A number that is no item's value is refused the same way, before the FMU sees it.
    seven = _cosim(cli, fmu_dir, tmp_path / "seven.csv", "--param", "FSMC.law=7")
    assert seven.returncode != 0
    assert ("7 is not the value of an item of Law (fsmc = 1, smc = 2, boundary_layer = 3, "
            "super_twisting = 4, implicit_fsmc = 5, implicit_super_twisting = 6)") in seven.stderr, seven.stderr
    assert not (tmp_path / "seven.csv").exists()


def test_cosim_reference_passes_and_names_a_deviation(cli, fmu_dir, tmp_path):
    ref = tmp_path / "ref.csv"
    assert _cosim(cli, fmu_dir, ref, "--param", "FSMC.law=2").returncode == 0
    same = _cosim(cli, fmu_dir, tmp_path / "run.csv", "--param", "FSMC.law=2",
                  "--reference", str(ref), "--rtol", "0", "--atol", "0")
    assert same.returncode == 0, same.stderr
    assert "matches" in same.stdout
    # Another law is a deviation: the CLI fails and names variable, time and size.
    other = _cosim(cli, fmu_dir, tmp_path / "run2.csv", "--param", "FSMC.law=1",
                   "--reference", str(ref), "--rtol", "1e-6", "--atol", "1e-9")
    assert other.returncode != 0
    assert "FSMC.u at t = " in other.stderr, other.stderr
    assert "|error| = " in other.stderr
    # A tampered reference value is found at its time.
    lines = ref.read_text().splitlines()
    header = lines[0].split(",")
    column = header.index('"Plant.x[2]"')
    fields = lines[501].split(",")
    fields[column] = repr(float(fields[column]) + 1e-3)
    lines[501] = ",".join(fields)
    ref.write_text("\n".join(lines) + "\n")
    tampered = _cosim(cli, fmu_dir, tmp_path / "run3.csv", "--param", "FSMC.law=2",
                      "--reference", str(ref), "--rtol", "1e-9", "--atol", "1e-9")
    assert tampered.returncode != 0
    assert "Plant.x[2] at t = 0.5 s" in tampered.stderr, tampered.stderr
