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
from cosim import Slave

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


def disturbed_loop(controller, plant, start, bound, frequency, stop, step=1e-3):
    """Jacobi coupling in fmpy (plant x -> controller x, controller u -> plant u) with
    d = bound sin(frequency t) held over each step on the plant's disturbance input d."""
    ctrl, pl = Slave(controller, "FSMC"), Slave(plant, "Plant")
    ctrl.start()
    pl.start(parameters=start)
    states = [n for n in pl.outputs if n in ctrl.inputs]
    rows = []
    n_steps = int(round(stop / step))
    for k in range(n_steps + 1):
        t = k * step
        x = pl.get(states)
        ctrl.fmu.setReal([ctrl.vr[n] for n in states], x)
        u = ctrl.get(["u"])[0]
        d = bound * np.sin(frequency * t)
        pl.fmu.setReal([pl.vr["u"], pl.vr["d"]], [u, d])
        rows.append([t, u, *x])
        if k == n_steps:
            break
        ctrl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        pl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
    ctrl.close()
    pl.close()
    data = np.array(rows)
    return data[:, 0], data[:, 1], data[:, 2:]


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
    bound, rate = float(flags[flags.index("--disturbance-bound") + 1]), float(flags[flags.index("--disturbance-rate-bound") + 1])
    name, step = stepped
    index = int(name[2:-1]) - 1
    u_max = float(flags[-1].split("=")[1])
    for d_bound in (0.0, bound):
        # Calm, then under the bounding disturbance (both bounds attained).
        t, u, x = disturbed_loop(controller, plant, start, d_bound, rate / bound, stop)
        assert abs(x[0, index] - step) < 1e-12
        assert np.all(np.abs(u) <= u_max)
        assert np.all(np.isfinite(x))
        # Back within 2 % of the step over the last 20 % of the run.
        late = np.abs(x[t >= 0.8 * stop]).max(axis=0)
        assert np.all(late < 0.02 * step), (model, d_bound, late)
