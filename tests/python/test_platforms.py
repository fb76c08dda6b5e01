"""The release FMUs (`fsmc export --platforms all`) as fmpy sees them: the FMI 2.0 FMUs and the
FMI 3.0 ones (arrays, scalars and the clocked controller, in fmi3/, fmi3/scalar/, fmi3/clocked/).

tests/run.sh builds them after the cross build (tests/cross/build.sh) and names their directory
in FSMC_RELEASE_FMUS; without that variable (a plain `pytest`, no cross toolchains) these tests
are skipped with that reason.
"""

import os
import pathlib
import subprocess
import sys
import zipfile

import pytest
from fmpy import read_model_description, supported_platforms
from fmpy.validation import validate_fmu

# The platforms as fmpy names them (it knows no aarch64 Linux: that binary is checked by name).
PLATFORMS = {"linux64", "win64", "darwin64"}
EXTENSIONS = {"linux64": "so", "win64": "dll", "darwin64": "dylib"}
# FMI 3.0's folders: the universal macOS binary in both macOS folders, and aarch64 Linux.
FOLDERS3 = {
    "x86_64-linux": "so",
    "x86_64-windows": "dll",
    "x86_64-darwin": "dylib",
    "aarch64-darwin": "dylib",
    "aarch64-linux": "so",
}
# Where the FMI 3.0 FMUs of an export go, relative to its --out-dir.
FMI3_DIRS = ["fmi3", "fmi3/scalar", "fmi3/clocked"]


def _release_dir():
    directory = os.environ.get("FSMC_RELEASE_FMUS")
    if not directory:
        pytest.skip("FSMC_RELEASE_FMUS is not set (tests/run.sh sets it after tests/cross/build.sh)")
    return pathlib.Path(directory)


@pytest.fixture(scope="module")
def release_fmus():
    directory = _release_dir()
    fmus = sorted(directory.glob("*.fmu"))
    assert fmus, f"no .fmu in {directory}"
    return fmus


@pytest.fixture(scope="module")
def release_fmus3():
    """The FMI 3.0 release FMUs, each with its path relative to the release directory."""
    directory = _release_dir()
    fmus = [(fmu, fmu.relative_to(directory)) for d in FMI3_DIRS for fmu in sorted((directory / d).glob("*.fmu"))]
    # Every shipped design in both FMI 3.0 forms, and the clocked controller.
    assert len(fmus) == 2 * 5 + 1, f"FMI 3.0 FMUs in {directory}: {[str(r) for _, r in fmus]}"
    return fmus


def _binaries(fmu):
    with zipfile.ZipFile(fmu) as z:
        return sorted(n for n in z.namelist() if n.startswith("binaries/") and not n.endswith("/"))


def test_fmpy_sees_every_platform(release_fmus):
    for fmu in release_fmus:
        assert set(supported_platforms(str(fmu))) == PLATFORMS, fmu.name
        out = subprocess.run(
            [sys.executable, "-m", "fmpy", "info", str(fmu)], capture_output=True, text=True, check=True
        ).stdout
        line = next(l for l in out.splitlines() if l.strip().startswith("Platforms"))
        listed = {p.strip() for p in line.split(None, 1)[1].split(",")}
        assert listed == PLATFORMS, line


def test_fmpy_validates_the_release_fmus(release_fmus):
    for fmu in release_fmus:
        problems = validate_fmu(str(fmu))
        assert not problems, f"{fmu.name}: {problems}"


def test_one_binary_per_platform_under_the_model_identifier(release_fmus):
    for fmu in release_fmus:
        ident = read_model_description(str(fmu)).coSimulation.modelIdentifier
        with zipfile.ZipFile(fmu) as z:
            binaries = sorted(n for n in z.namelist() if n.startswith("binaries/") and not n.endswith("/"))
        assert binaries == sorted(f"binaries/{p}/{ident}.{EXTENSIONS[p]}" for p in PLATFORMS), fmu.name


def test_description_and_resources_are_those_of_the_default_export(release_fmus, fmu_dir):
    # One modelDescription.xml (same GUID) and one resources/ whatever the binaries: the
    # default linux64-only export and the release export differ in binaries/ (and the
    # documentation's list of platforms) only.
    for fmu in release_fmus:
        default = fmu_dir / fmu.name
        with zipfile.ZipFile(fmu) as release, zipfile.ZipFile(default) as plain:
            for name in plain.namelist():
                if name.startswith("resources/") or name == "modelDescription.xml":
                    assert release.read(name) == plain.read(name), f"{fmu.name}: {name}"
            assert sorted(n for n in release.namelist() if n.startswith("resources/")) == sorted(
                n for n in plain.namelist() if n.startswith("resources/")
            )


def test_fmpy_sees_every_platform_of_the_fmi3_fmus(release_fmus3):
    for fmu, relative in release_fmus3:
        assert set(supported_platforms(str(fmu))) == PLATFORMS, relative
        assert read_model_description(str(fmu)).fmiVersion == "3.0", relative


def test_fmpy_validates_the_fmi3_release_fmus(release_fmus3):
    for fmu, relative in release_fmus3:
        problems = validate_fmu(str(fmu))
        assert not problems, f"{relative}: {problems}"


def test_one_binary_per_fmi3_folder_under_the_model_identifier(release_fmus3):
    for fmu, relative in release_fmus3:
        ident = read_model_description(str(fmu)).coSimulation.modelIdentifier
        expected = sorted(f"binaries/{folder}/{ident}.{ext}" for folder, ext in FOLDERS3.items())
        assert _binaries(fmu) == expected, relative


def test_fmi3_description_and_resources_are_those_of_the_default_export(release_fmus3, fmu_dir):
    # As for FMI 2.0: the same modelDescription.xml (same instantiation token) and resources/
    # as the linux64-only export of the same FMU.
    for fmu, relative in release_fmus3:
        default = fmu_dir / relative
        with zipfile.ZipFile(fmu) as release, zipfile.ZipFile(default) as plain:
            names = [n for n in plain.namelist() if n.startswith("resources/") or n == "modelDescription.xml"]
            assert "modelDescription.xml" in names, relative
            for name in names:
                assert release.read(name) == plain.read(name), f"{relative}: {name}"
            assert sorted(n for n in release.namelist() if n.startswith("resources/")) == sorted(
                n for n in plain.namelist() if n.startswith("resources/")
            ), relative
