"""The FMI 3.0 FMUs (target/fmu/fmi3, the scalar form in fmi3/scalar) in fmpy: the validator,
simulate_fmu, and hand-written loops with fmpy's FMU3Slave, against the FMI 2.0 FMUs of the
same designs in fmpy's FMU2Slave (an independent host path: another version of the standard,
another set of C functions, the same models)."""

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from cosim import Slave, closed_loop
from cosim3 import Slave3

SHIPPED = ["FSMC", "Plant", "RemusSteering", "FSMC_Heading", "FSMC_Heading_Integral"]


@pytest.fixture(scope="session")
def fmi3_dir(fmu_dir):
    d = fmu_dir / "fmi3"
    assert d.is_dir(), "fsmc export writes the FMI 3.0 FMUs into target/fmu/fmi3"
    return d


def fmi3_fmus(fmi3_dir):
    return [fmi3_dir / f"{n}.fmu" for n in SHIPPED] + [fmi3_dir / "scalar" / f"{n}.fmu" for n in SHIPPED]


def test_every_fmi3_fmu_is_exported_and_validates(fmi3_dir):
    for path in fmi3_fmus(fmi3_dir):
        assert path.is_file(), path
        problems = validate_fmu(str(path))
        assert problems == [], f"{path}: {problems}"
        md = read_model_description(str(path))
        assert md.fmiVersion == "3.0"
        assert [v.name for v in md.modelVariables if v.causality == "independent"] == ["time"]


def test_arrays_and_scalars_declare_the_same_values(fmi3_dir, fmu_dir):
    arrays = read_model_description(str(fmi3_dir / "FSMC.fmu"))
    scalars = read_model_description(str(fmi3_dir / "scalar" / "FSMC.fmu"))
    v2 = read_model_description(str(fmu_dir / "FSMC.fmu"))
    by_name = {v.name: v for v in arrays.modelVariables}
    assert [int(d.start) for d in by_name["x"].dimensions] == [2]
    assert [int(d.start) for d in by_name["A"].dimensions] == [2, 2]
    assert by_name["law"].type == "Enumeration"
    # The scalar form names each element as FMI 2.0 does.
    names2 = [v.name for v in v2.modelVariables]
    names3 = [v.name for v in scalars.modelVariables if v.name != "time"]
    assert names3 == names2
    # Units only through declared types (rust-fmi refuses unit= on a Float64).
    assert by_name["sample_period"].declaredType.unit == "s"


def test_simulate_plant_alone_equals_fmi2(fmi3_dir, fmu_dir):
    """fmpy's simulate_fmu drives the FMI 3.0 plant (DefaultExperiment, no inputs) and gives the
    trajectory of the FMI 2.0 plant to 1e-12."""
    r3 = simulate_fmu(str(fmi3_dir / "Plant.fmu"), stop_time=2.0, output_interval=1e-3)
    r2 = simulate_fmu(str(fmu_dir / "Plant.fmu"), stop_time=2.0, output_interval=1e-3)
    assert len(r3) == len(r2) > 1000
    np.testing.assert_allclose(r3["time"], r2["time"], rtol=0, atol=1e-12)
    x3 = np.asarray(r3["x"])
    np.testing.assert_allclose(x3[:, 0], r2["x[1]"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(x3[:, 1], r2["x[2]"], rtol=0, atol=1e-12)
    assert np.all(np.isfinite(x3)) and np.max(np.abs(x3)) > 0


def test_simulate_controller_gives_the_hand_values(fmi3_dir):
    """At x = (1, 1), x_ref = 0: omega(0) = -42.08 and sigma_hat(0) = 7 (docs/maths.md's
    hand computation), in both forms."""
    for path, start in [
        (fmi3_dir / "FSMC.fmu", {"x": [1.0, 1.0]}),
        (fmi3_dir / "scalar" / "FSMC.fmu", {"x[1]": 1.0, "x[2]": 1.0}),
    ]:
        r = simulate_fmu(str(path), stop_time=0.01, start_values=start)
        assert math.isclose(r["omega"][0], -42.08, abs_tol=1e-12), r["omega"][0]
        assert math.isclose(r["sigma_hat"][0], 7.0, abs_tol=1e-12), r["sigma_hat"][0]


class Fmi2:
    """cosim.Slave behind Slave3's interface."""

    def __init__(self, path, name):
        self.s = Slave(str(path), name)
        self.outputs, self.inputs = self.s.outputs, self.s.inputs

    def start(self):
        self.s.start()

    def get(self, names):
        return list(self.s.get(names))

    def set(self, names, values):
        self.s.fmu.setReal([self.s.vr[n] for n in names], list(values))

    def step(self, t, h):
        self.s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def close(self):
        self.s.close()


def slave(path, name):
    version = read_model_description(str(path)).fmiVersion
    return Slave3(str(path), name) if version.startswith("3.") else Fmi2(path, name)


def loop(ctrl_path, plant_path, order, stop=10.0, step=1e-3):
    """The Jacobi loop of cosim.closed_loop. order "2.0": set the inputs of t_k, then record
    (what cosim does); order "3.0": record every output first, then set, then step (an FMI 3.0
    importer does not get after set in Step Mode)."""
    ctrl, plant = slave(ctrl_path, "FSMC"), slave(plant_path, "Plant")
    ctrl.start()
    plant.start()
    to_ctrl = [n for n in plant.outputs if n in ctrl.inputs]
    to_plant = [n for n in ctrl.outputs if n in plant.inputs]
    assert to_ctrl and to_plant
    rows = []
    n = int(round(stop / step))
    for k in range(n + 1):
        t = k * step
        c = dict(zip(ctrl.outputs, ctrl.get(ctrl.outputs)))
        p = dict(zip(plant.outputs, plant.get(plant.outputs)))
        if order == "3.0":
            rows.append([t] + [c[o] for o in ctrl.outputs] + [p[o] for o in plant.outputs])
        ctrl.set(to_ctrl, [p[x] for x in to_ctrl])
        plant.set(to_plant, [c[u] for u in to_plant])
        if order == "2.0":
            rows.append([t] + ctrl.get(ctrl.outputs) + plant.get(plant.outputs))
        if k == n:
            break
        ctrl.step(t, step)
        plant.step(t, step)
    columns = ["time"] + [f"FSMC.{o}" for o in ctrl.outputs] + [f"Plant.{o}" for o in plant.outputs]
    ctrl.close()
    plant.close()
    data = np.array(rows)
    return {c: data[:, i] for i, c in enumerate(columns)}


@pytest.fixture(scope="module")
def reference(fmu_dir):
    """The FMI 2.0 loop (cosim.closed_loop, FMU2Slave, FSMC.fmu + Plant.fmu)."""
    return closed_loop(str(fmu_dir / "FSMC.fmu"), str(fmu_dir / "Plant.fmu"))


@pytest.mark.parametrize(
    "ctrl, plant",
    [
        ("fmi3/FSMC.fmu", "fmi3/Plant.fmu"),
        ("fmi3/FSMC.fmu", "Plant.fmu"),
        ("fmi3/scalar/FSMC.fmu", "fmi3/scalar/Plant.fmu"),
    ],
)
def test_fmi3_loops_equal_the_fmi2_loop(fmu_dir, reference, ctrl, plant):
    got = loop(fmu_dir / ctrl, fmu_dir / plant, order="2.0")
    assert set(got) == set(reference)
    for column, values in reference.items():
        np.testing.assert_allclose(got[column], values, rtol=0, atol=1e-12, err_msg=column)
    assert np.max(np.abs(reference["FSMC.u"])) > 0.1, "the loop does something"


def test_fmi3_order_gives_the_same_trajectory(fmu_dir, reference):
    """Strict FMI 3.0 order (no get after set in Step Mode): under law = fsmc, u does not
    depend on x of the same sample, so u and the plant state are those of the 2.0 loop."""
    got = loop(fmu_dir / "fmi3/FSMC.fmu", fmu_dir / "fmi3/Plant.fmu", order="3.0")
    for column in ["FSMC.u", "Plant.x[1]", "Plant.x[2]"]:
        np.testing.assert_allclose(got[column], reference[column], rtol=0, atol=1e-12, err_msg=column)


def test_fmu_state_round_trip_through_bytes(fmi3_dir):
    """Get and serialize at 5 s, run to 6 s, deserialize and set, run again: the same values
    to the bit; a flipped byte is refused."""
    s = Slave3(str(fmi3_dir / "FSMC.fmu"), "FSMC")
    s.start()
    h = 1e-3

    def run(k0, k1):
        out = []
        for k in range(k0, k1):
            t = k * h
            s.set(["x[1]", "x[2]"], [math.sin(t), math.cos(3 * t)])
            s.step(t, h)
            out.append(s.get(s.outputs))
        return out

    run(0, 5000)
    state = s.fmu.getFMUState()
    data = s.fmu.serializeFMUState(state)
    first = run(5000, 6000)
    restored = s.fmu.deserializeFMUState(data)
    s.fmu.setFMUState(restored)
    assert run(5000, 6000) == first
    bad = bytearray(data)
    bad[len(bad) // 2] ^= 1
    with pytest.raises(FMICallException):
        s.fmu.deserializeFMUState(bytes(bad))
    s.fmu.freeFMUState(state)
    s.fmu.freeInstance()


def test_bad_calls_are_refused_with_a_message(fmi3_dir):
    messages = []

    def log(env, status, category, message):
        messages.append(message.decode())

    s = Slave3(str(fmi3_dir / "FSMC.fmu"), "FSMC")
    s.fmu.instantiate(logMessage=log)
    x = s.variables["x"][0]
    with pytest.raises(FMICallException):
        s.fmu.getFloat64([x])  # fmpy passes nValues = 1 for an array of 2
    assert "nValues = 1, but the 1 value references have 2 values (x has 2)" in messages[-1], messages
    s.fmu.reset()
    with pytest.raises(FMICallException):
        s.fmu.setFloat64([x], [float("nan"), 0.0])
    assert "not finite" in messages[-1], messages
    s.fmu.reset()
    with pytest.raises(FMICallException):
        s.fmu.setInt64([s.variables["law"][0]], [99])
    assert "99 is not an item of Law" in messages[-1], messages
    s.fmu.reset()
    with pytest.raises(FMICallException):
        s.fmu.getFloat64([9999])
    assert "unknown value reference 9999" in messages[-1], messages
    s.fmu.freeInstance()


def test_cli_exports_one_fmi3_fmu_of_a_design(cli, tmp_path):
    import subprocess

    from conftest import ROOT

    for form, extra in [("arrays", []), ("scalars", ["--form", "scalars"])]:
        out = tmp_path / f"FSMC_{form}.fmu"
        r = subprocess.run([str(cli), "export", "--design", "fmu/FSMC.toml", "--fmi", "3", "--output", str(out)] + extra,
                           cwd=ROOT, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        assert "FMI 3.0" in r.stdout and "x86_64-linux" in r.stdout, r.stdout
        assert validate_fmu(str(out)) == []
        names = [v.name for v in read_model_description(str(out)).modelVariables]
        assert ("x" in names) == (form == "arrays") and ("x[1]" in names) == (form == "scalars")
    r = subprocess.run([str(cli), "export", "--design", "fmu/FSMC.toml", "--form", "scalars", "--output",
                        str(tmp_path / "no.fmu")], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode != 0 and "--form scalars needs --fmi 3" in r.stderr, r.stderr
    assert not (tmp_path / "no.fmu").exists()


def sample_clock(path):
    """(value reference, interval) of the FMU's <Clock>, read from its XML (fmpy 0.3 does not
    keep intervalDecimal)."""
    import xml.etree.ElementTree as ET
    import zipfile

    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    clocks = root.findall("./ModelVariables/Clock")
    assert len(clocks) == 1
    return int(clocks[0].get("valueReference")), float(clocks[0].get("intervalDecimal"))


def clocked_loop(fmi3_dir, plant_path, per_tick, stop=2.0):
    """FSMC with its sample as an input clock (fmi3/clocked/FSMC.fmu) on a plant, with
    `per_tick` host steps per sample: at each tick Event Mode, x set, the clock activated, the
    sample's outputs read, fmi3UpdateDiscreteStates, Step Mode; between ticks the outputs are
    held. Rows as in cosim.closed_loop (time, FSMC outputs, plant outputs) at every host step."""
    ctrl = Slave3(str(fmi3_dir / "clocked" / "FSMC.fmu"), "FSMC")
    plant = slave(plant_path, "Plant")
    clock_vr, ts = sample_clock(fmi3_dir / "clocked" / "FSMC.fmu")
    h = ts / per_tick
    ctrl.fmu.instantiate(eventModeUsed=True)
    ctrl.fmu.enterInitializationMode(startTime=0.0)
    ctrl.fmu.exitInitializationMode()  # Event Mode at the first tick
    plant.start()
    x_names = [n for n in plant.outputs if n in ctrl.inputs]
    rows = []
    ticks = int(round(stop / ts))
    for k in range(ticks + 1):
        if k > 0:
            ctrl.fmu.enterEventMode()
        p = dict(zip(plant.outputs, plant.get(plant.outputs)))
        ctrl.set(x_names, [p[n] for n in x_names])
        ctrl.fmu.setClock([clock_vr], [True])
        c = dict(zip(ctrl.outputs, ctrl.get(ctrl.outputs)))
        need_update, terminate, *_ = ctrl.fmu.updateDiscreteStates()
        assert not need_update and not terminate
        ctrl.fmu.enterStepMode()
        for i in range(per_tick if k < ticks else 1):
            j = k * per_tick + i
            t = j * h
            if i > 0:
                p = dict(zip(plant.outputs, plant.get(plant.outputs)))
            plant.set(["u"], [c["u"]])
            rows.append([t] + [c[o] for o in ctrl.outputs] + [p[o] for o in plant.outputs])
            if k == ticks:
                break
            ctrl.step(t, h)
            plant.step(t, h)
    columns = ["time"] + [f"FSMC.{o}" for o in ctrl.outputs] + [f"Plant.{o}" for o in plant.outputs]
    ctrl.close()
    plant.close()
    data = np.array(rows)
    return {c: data[:, i] for i, c in enumerate(columns)}, ts


@pytest.mark.parametrize("per_tick", [1, 2, 4])
def test_clocked_law_runs_at_the_ticks_and_equals_fmi2(fmi3_dir, fmu_dir, per_tick):
    """The law runs exactly at the clock's ticks whatever the host step, and the run equals
    the FMI 2.0 FSMC (its own sample clock, sample_period = Ts) at the same host step, at
    every sample instant and in between, to 1e-12."""
    got, ts = clocked_loop(fmi3_dir, fmi3_dir / "Plant.fmu", per_tick)
    h = ts / per_tick
    ref = closed_loop(str(fmu_dir / "FSMC.fmu"), str(fmu_dir / "Plant.fmu"), stop=2.0, step=h)
    assert len(got["time"]) == len(ref["time"])
    for column, values in ref.items():
        np.testing.assert_allclose(got[column], values, rtol=0, atol=1e-12, err_msg=f"{column}, {per_tick} steps per tick")
    # u changes only at the ticks: constant over the host steps inside each sample.
    u = got["FSMC.u"].reshape(-1)
    for k in range(0, len(u) - per_tick, per_tick):
        assert np.all(u[k:k + per_tick] == u[k]), k
    assert np.max(np.abs(np.diff(u[::per_tick]))) > 0


def test_clocked_refuses_a_step_over_a_tick_and_a_step_without_it(fmi3_dir):
    messages = []

    def log(env, status, category, message):
        messages.append(message.decode())

    ctrl = Slave3(str(fmi3_dir / "clocked" / "FSMC.fmu"), "FSMC")
    clock_vr, ts = sample_clock(fmi3_dir / "clocked" / "FSMC.fmu")
    with pytest.raises(Exception):
        ctrl.fmu.instantiate(eventModeUsed=False, logMessage=log)
    assert "needs Event Mode" in messages[-1], messages
    ctrl.fmu.instantiate(eventModeUsed=True, logMessage=log)
    ctrl.fmu.enterInitializationMode(startTime=0.0)
    ctrl.fmu.exitInitializationMode()
    ctrl.fmu.enterStepMode()
    with pytest.raises(FMICallException):
        ctrl.fmu.doStep(0.0, ts / 2)
    assert "which was not activated" in messages[-1], messages
    ctrl.fmu.reset()
    ctrl.fmu.enterInitializationMode(startTime=0.0)
    ctrl.fmu.exitInitializationMode()
    import ctypes

    vrs = (ctypes.c_uint32 * 1)(clock_vr)
    intervals, qualifiers = (ctypes.c_double * 1)(), (ctypes.c_int * 1)()
    ctrl.fmu.getIntervalDecimal(vrs, intervals, qualifiers)
    assert list(intervals) == [ts] and list(qualifiers) == [1], "Ts, fmi3IntervalUnchanged"
    ctrl.fmu.setClock([clock_vr], [True])
    ctrl.fmu.updateDiscreteStates()
    ctrl.fmu.enterStepMode()
    with pytest.raises(FMICallException):
        ctrl.fmu.doStep(0.0, 1.5 * ts)
    assert "passes the tick of sample" in messages[-1], messages
    ctrl.fmu.freeInstance()
