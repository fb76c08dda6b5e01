"""FMI 3.0 slaves for the hand-written co-simulations: fmpy's FMU3Slave behind the same
name-based interface as cosim.Slave, so that a loop can mix 2.0 and 3.0 FMUs. Array variables
are addressed element by element by their 2.0 names (`x[1]`, `A[2,1]`): a read of several
elements passes nValues = the number of values, as FMI 3.0 requires."""

import itertools
import shutil

from fmpy import read_model_description, extract
from fmpy.fmi3 import FMU3Slave


def element_names(variable):
    """The scalar names of an FMI 3.0 variable, row by row (`x` of size 2: x[1], x[2])."""
    dims = [int(d.start) for d in variable.dimensions]
    if not dims:
        return [variable.name]
    return [
        f"{variable.name}[{','.join(str(i + 1) for i in index)}]"
        for index in itertools.product(*(range(d) for d in dims))
    ]


class Slave3:
    def __init__(self, path, instance_name, fmi_call_logger=None):
        self.md = read_model_description(path)
        assert self.md.fmiVersion.startswith("3."), f"{path} is FMI {self.md.fmiVersion}"
        self.dir = extract(path)
        self.fmu = FMU3Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
            fmiCallLogger=fmi_call_logger,
        )
        # element name -> (value reference of its variable, position in it)
        self.element = {}
        self.variables = {}
        self.outputs, self.inputs = [], []
        for v in self.md.modelVariables:
            names = element_names(v)
            self.variables[v.name] = (v.valueReference, len(names))
            for k, n in enumerate(names):
                self.element[n] = (v.valueReference, k)
            if v.causality == "output":
                self.outputs += names
            elif v.causality == "input":
                self.inputs += names
        self.name = instance_name

    def start(self, t0=0.0, parameters=None):
        self.fmu.instantiate()
        for name, value in (parameters or {}).items():
            self.set([name], [value])
        self.fmu.enterInitializationMode(startTime=t0)
        self.fmu.exitInitializationMode()

    def _whole(self, names):
        """The variables covering `names` (each whole, in first-seen order)."""
        vrs = []
        for n in names:
            vr = self.element[n][0]
            if vr not in vrs:
                vrs.append(vr)
        return vrs

    def read_all(self, names):
        """{element name: value} for every element of the variables of `names`."""
        vrs = self._whole(names)
        counts = {vr: n for vr, n in self.variables.values()}
        values = self.fmu.getFloat64(vrs, nValues=sum(counts[vr] for vr in vrs))
        by_vr, pos = {}, 0
        for vr in vrs:
            by_vr[vr] = values[pos:pos + counts[vr]]
            pos += counts[vr]
        return {n: by_vr[self.element[n][0]][self.element[n][1]] for n in names}

    def get(self, names):
        values = self.read_all(names)
        return [values[n] for n in names]

    def set(self, names, values):
        """Sets elements; an array is written whole (its other elements as they are)."""
        given = dict(zip(names, values))
        vrs = self._whole(names)
        counts = {vr: n for vr, n in self.variables.values()}
        current = {}
        partial = [vr for vr in vrs
                   if any(self.element[n][0] == vr for n in names)
                   and sum(1 for n in names if self.element[n][0] == vr) < counts[vr]]
        if partial:
            current = self.read_all([n for n, (vr, _) in self.element.items() if vr in partial])
        flat = []
        for vr in vrs:
            members = sorted((k, n) for n, (v, k) in self.element.items() if v == vr)
            flat += [given.get(n, current.get(n)) for _, n in members]
        self.fmu.setFloat64(vrs, flat)

    def step(self, t, h):
        event, terminate, early, last = self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        assert not event and not terminate and not early, (event, terminate, early)
        assert last == t + h, (last, t + h)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)
