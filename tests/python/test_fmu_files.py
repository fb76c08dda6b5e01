"""Static checks of every FMU the project builds: fmpy's validator, the exported symbols,
the shared libraries the binary needs, the archive layout."""

import subprocess
import tempfile
import zipfile

import pytest
from fmpy.validation import validate_fmu

FMI2_FUNCTIONS = """
fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate fmi2Reset
fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger fmi2SetBoolean
fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate fmi2SerializedFMUstateSize
fmi2SerializeFMUstate fmi2DeSerializeFMUstate fmi2GetDirectionalDerivative
fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives fmi2DoStep fmi2CancelStep fmi2GetStatus
fmi2GetRealStatus fmi2GetIntegerStatus fmi2GetBooleanStatus fmi2GetStringStatus
""".split()

# glibc's parts and the unwinder: present on every Linux system that runs FMUs.
ALLOWED_LIBRARIES = {"libc.so.6", "libm.so.6", "libgcc_s.so.1", "ld-linux-x86-64.so.2"}


def test_the_fmus_exist(all_fmus):
    names = {p.name for p in all_fmus}
    assert {"FSMC.fmu", "Plant.fmu"} <= names


def test_fmpy_validate_finds_no_problems(all_fmus):
    for fmu in all_fmus:
        problems = validate_fmu(str(fmu))
        assert problems == [], f"{fmu.name}: {problems}"


def test_fmpy_validate_cli(all_fmus):
    for fmu in all_fmus:
        result = subprocess.run(["fmpy", "validate", str(fmu)], capture_output=True, text=True,
                                env=_venv_env())
        assert result.returncode == 0, result.stdout + result.stderr
        assert "No problems found" in result.stdout


def _venv_env():
    import os
    import sys
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    return env


def _binary(fmu, tmp):
    with zipfile.ZipFile(fmu) as z:
        md = z.read("modelDescription.xml").decode()
        ident = md.split('modelIdentifier="')[1].split('"')[0]
        path = f"binaries/linux64/{ident}.so"
        assert path in z.namelist(), f"{fmu.name} lacks {path}"
        return z.extract(path, tmp)


def test_every_fmi2_function_is_exported(all_fmus):
    # The list above is the standard's: 25 common + 9 Co-Simulation functions, no duplicates.
    assert len(set(FMI2_FUNCTIONS)) == 34
    for fmu in all_fmus:
        with tempfile.TemporaryDirectory() as tmp:
            so = _binary(fmu, tmp)
            out = subprocess.run(["nm", "-D", "--defined-only", so], capture_output=True, text=True, check=True).stdout
            exported = {line.split()[-1] for line in out.splitlines() if line.strip()}
            missing = [f for f in FMI2_FUNCTIONS if f not in exported]
            assert not missing, f"{fmu.name}: missing {missing}"


def test_binary_depends_only_on_libc_and_libgcc(all_fmus):
    for fmu in all_fmus:
        with tempfile.TemporaryDirectory() as tmp:
            so = _binary(fmu, tmp)
            out = subprocess.run(["readelf", "-d", so], capture_output=True, text=True, check=True).stdout
            needed = {line.split("[")[1].rstrip("]") for line in out.splitlines() if "(NEEDED)" in line}
            assert needed <= ALLOWED_LIBRARIES, f"{fmu.name} needs {needed - ALLOWED_LIBRARIES}"


def test_archive_layout(all_fmus):
    for fmu in all_fmus:
        with zipfile.ZipFile(fmu) as z:
            names = z.namelist()
            assert "modelDescription.xml" in names
            assert "documentation/index.html" in names
            assert "resources/design.toml" in names
            assert all("\\" not in n for n in names)
