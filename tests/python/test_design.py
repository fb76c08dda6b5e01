"""`fsmc design` on plants the project does not ship (pythonfmu FMUs built here from
tests/plants/*.py), then the exported controller against the plant in fmpy: another host than
the project's master, which `fsmc design` verified with (tests/design_command.rs)."""

import os
import pathlib
import site
import subprocess
import sys
import sysconfig

import numpy as np
import pytest

from conftest import ROOT
from cosim import closed_loop

PLANTS = ROOT / "tests" / "plants"


def build(source, out_dir):
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(PLANTS / source), "-d", str(out_dir),
                    "--handle-state", "--no-external-tool"], check=True, capture_output=True)


def master_env():
    """pythonfmu's binary needs libpython preloaded and the site-packages on the path inside
    the Rust master (a process that is not Python)."""
    lib = os.path.join(sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("INSTSONAME"))
    assert os.path.isfile(lib), f"{lib}: this Python has no shared libpython"
    return dict(os.environ, LD_PRELOAD=lib, PYTHONPATH=site.getsitepackages()[0])


CASES = [
    # model, source, states, flags, start (plant parameters), the stepped state, stop
    ("MassSpringDamper", "mass_spring_damper.py", "x[1],x[2]",
     ["--disturbance", "d", "--disturbance-bound", "1", "--disturbance-rate-bound", "2", "--u-min=-10", "--u-max=10"],
     {"x0[1]": 0.5}, ("x[1]", 0.5), 10.0),
    ("DcMotor", "dc_motor.py", "x[1],x[2],x[3]",
     ["--disturbance", "d", "--disturbance-bound", "0.5", "--disturbance-rate-bound", "5", "--u-min=-48", "--u-max=48"],
     {"x0[1]": 1.0}, ("x[1]", 1.0), 10.0),
    ("CartPole", "cart_pole.py", "x[1],x[2],x[3],x[4]",
     ["--disturbance", "d", "--disturbance-bound", "0.5", "--disturbance-rate-bound", "2.5", "--u-min=-20", "--u-max=20"],
     {"x0[3]": 0.1}, ("x[3]", 0.1), 6.0),
]


@pytest.mark.parametrize("model,source,states,flags,start,stepped,stop", CASES, ids=[c[0] for c in CASES])
def test_designed_controller_converges_in_fmpy(cli, tmp_path, model, source, states, flags, start, stepped, stop):
    build(source, tmp_path)
    plant = tmp_path / f"{model}.fmu"
    design = tmp_path / "designs" / f"{model}.toml"
    r = subprocess.run([str(cli), "design", "--plant", str(plant), "--input", "u", "--states", states, *flags,
                        "--sample-period", "0.001", "--no-verify", "-o", str(design)],
                       capture_output=True, text=True, cwd=ROOT, env=master_env())
    assert r.returncode == 0, r.stdout + r.stderr
    controller = design.with_suffix(".fmu")
    run = closed_loop(controller, plant, stop=stop, step=1e-3, plant_parameters=start)
    t = run["time"]
    name, step = stepped
    assert abs(run[f"Plant.{name}"][0] - step) < 1e-12
    u_max = float(flags[-1].split("=")[1])
    assert np.all(np.abs(run["FSMC.u"]) <= u_max)
    n = len(states.split(","))
    for i in range(1, n + 1):
        x = run[f"Plant.x[{i}]"]
        assert np.all(np.isfinite(x))
        # Back within 2 % of the step over the last 20 % of the run.
        late = np.abs(x[t >= 0.8 * stop]).max()
        assert late < 0.02 * step, (model, i, late)
