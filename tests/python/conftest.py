import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "target" / "fmu"
CLI = ROOT / "target" / "release" / "fsmc"

sys.path.insert(0, str(pathlib.Path(__file__).parent))


def _ensure_built():
    if not (FMU_DIR / "FSMC.fmu").exists() or not (FMU_DIR / "Plant.fmu").exists():
        subprocess.run(["cargo", "run", "--release", "--quiet", "--", "export"], cwd=ROOT, check=True)


@pytest.fixture(scope="session")
def fmu_dir():
    _ensure_built()
    return FMU_DIR


@pytest.fixture(scope="session")
def cli():
    _ensure_built()
    return CLI


@pytest.fixture(scope="session")
def all_fmus(fmu_dir):
    """Every FMU the project builds."""
    return sorted(fmu_dir.glob("*.fmu"))
