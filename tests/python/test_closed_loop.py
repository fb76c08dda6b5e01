"""FSMC.fmu against Plant.fmu in fmpy (FMU2Slave, Jacobi coupling), and the same run in the
project's own master: the paper's example, x0 = (1, 1), d = cos 2t, h = 1 ms, 10 s."""

import csv
import subprocess

import numpy as np
import pytest

from cosim import closed_loop


@pytest.fixture(scope="module")
def fmpy_run(fmu_dir):
    return closed_loop(fmu_dir / "FSMC.fmu", fmu_dir / "Plant.fmu", stop=10.0, step=1e-3)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return {name: data[:, i] for i, name in enumerate(header)}


def norm_x(run):
    return np.hypot(run["Plant.x[1]"], run["Plant.x[2]"])


def test_sigma_hat_reaches_zero_before_one_second(fmpy_run):
    t, s = fmpy_run["time"], fmpy_run["FSMC.sigma_hat"]
    # sigma_hat(0) = (CA + lambda C) x0 = 5 + 2 = 7 for x0 = (1, 1), u0 = 0, d_hat(0) = 0.
    assert s[0] == pytest.approx(7.0, abs=1e-12)
    crossing = np.nonzero(np.sign(s) != np.sign(s[0]))[0]
    assert crossing.size > 0 and t[crossing[0]] < 1.0, "sigma_hat did not change sign before 1 s"


def test_state_converges(fmpy_run):
    t, x = fmpy_run["time"], norm_x(fmpy_run)
    assert np.all(x[t >= 6.0] < 0.05), f"max |x| after 6 s = {x[t >= 6.0].max()}"


def test_estimator_follows_the_disturbance(fmpy_run):
    # The estimator is a low-pass filter of d with bandwidth ~102 rad/s: after its transient,
    # d_hat follows d = cos 2t within the filter lag and the sampled-sign ripple.
    t = fmpy_run["time"]
    err = np.abs(fmpy_run["Plant.d"] - fmpy_run["FSMC.d_hat"])[t > 1.0]
    # Lag of a first-order filter: |d_dot|/a = 2/102.4 = 0.0195.
    assert err.max() < 0.03, err.max()


def test_fmpy_and_the_project_master_agree(fmpy_run, fmu_dir, cli, tmp_path):
    out = tmp_path / "master.csv"
    subprocess.run(
        [str(cli), "cosim", str(fmu_dir / "FSMC.fmu"), str(fmu_dir / "Plant.fmu"),
         "--stop", "10", "--step", "0.001", "--out", str(out), "--no-plot"],
        check=True,
    )
    master = read_csv(out)
    assert len(master["time"]) == len(fmpy_run["time"]) == 10001
    for name, column in fmpy_run.items():
        assert name in master, f"{name} missing from the master's CSV ({list(master)})"
        np.testing.assert_allclose(master[name], column, rtol=0, atol=1e-12, err_msg=name)
