"""The Dask driver python/fsmc_dask_sweep.py on a LocalCluster of 2 worker processes: the small
REMUS study (studies/remus_small.toml, 50 runs) gives the table of a local `fsmc sweep`, byte
for byte, also when one worker process is killed (SIGKILL) while it runs a shard: Dask runs
the shard again and no row is lost or duplicated."""

import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

# dask[distributed] is in tests/python/requirements.txt: missing, this import fails the tests.
from dask import distributed  # noqa: E402

import fsmc_dask_sweep  # noqa: E402


@pytest.fixture(scope="module")
def study(tmp_path_factory, fmu_dir):
    text = (ROOT / "studies" / "remus_small.toml").read_text()
    text = text.replace('"../target/fmu/', f'"{fmu_dir}/')
    path = tmp_path_factory.mktemp("study") / "study.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def local_table(study, cli, tmp_path_factory):
    tables = []
    for threads in ("1", "2"):
        out = tmp_path_factory.mktemp(f"local{threads}")
        subprocess.run([str(cli), "sweep", str(study), "--out", str(out), "--threads", threads,
                        "--no-progress"], check=True, capture_output=True)
        tables.append((out / "table.csv").read_bytes())
    assert tables[0] == tables[1]
    return tables[0]


@pytest.fixture()
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def rows(table: bytes) -> list[int]:
    return [int(line.split(b",", 1)[0]) for line in table.splitlines()[1:]]


def test_dask_table_equals_the_local_one(study, cli, local_table, client, tmp_path):
    assert len(client.scheduler_info()["workers"]) == 2
    table = fsmc_dask_sweep.sweep(client, study, tmp_path / "out", cli=cli, shard_size=7, log=lambda _: None)
    assert table.read_bytes() == local_table
    assert rows(local_table) == list(range(50))
    assert (tmp_path / "out" / "summary.md").is_file()


def test_a_killed_worker_loses_and_duplicates_no_row(study, cli, local_table, client, tmp_path):
    killed = {}

    def kill_a_busy_worker():
        # Wait until a worker is running a shard, then SIGKILL its process.
        deadline = time.time() + 60
        while time.time() < deadline:
            busy = [w for w, tasks in client.processing().items() if tasks]
            done = [line for line in killed.get("log", []) if "done" in line]
            if busy and done:
                pids = client.run(os.getpid, workers=[busy[0]])
                killed["pid"] = pids[busy[0]]
                killed["tasks"] = client.processing()[busy[0]]
                os.kill(killed["pid"], signal.SIGKILL)
                return
            time.sleep(0.005)

    killed["log"] = []
    killer = threading.Thread(target=kill_a_busy_worker)
    killer.start()
    table = fsmc_dask_sweep.sweep(client, study, tmp_path / "out", cli=cli, shard_size=2,
                                  log=killed["log"].append)
    killer.join()
    assert "pid" in killed, "no worker was killed mid-study"
    assert killed["tasks"], "the killed worker was running a shard"
    assert table.read_bytes() == local_table
    journal = (tmp_path / "out" / "runs.csv").read_bytes()
    assert sorted(rows(journal)) == list(range(50)), "every run once in the merged journal"


def test_a_warm_started_study_on_dask_equals_the_local_one(cli, fmu_dir, client, tmp_path):
    # studies/remus_warm.toml (a shared 20 s trim, [warm_start]) with 12 runs: every shard
    # takes the snapshot itself, and the table is the local one byte for byte.
    text = (ROOT / "studies" / "remus_warm.toml").read_text()
    text = text.replace('"../target/fmu/', f'"{fmu_dir}/').replace("samples = 200", "samples = 12")
    assert "[warm_start]" in text
    warm = tmp_path / "warm.toml"
    warm.write_text(text)
    local = tmp_path / "local"
    subprocess.run([str(cli), "sweep", str(warm), "--out", str(local), "--threads", "2",
                    "--no-progress"], check=True, capture_output=True)
    table = fsmc_dask_sweep.sweep(client, warm, tmp_path / "dask", cli=cli, shard_size=5,
                                  log=lambda _: None)
    assert table.read_bytes() == (local / "table.csv").read_bytes()
    assert rows(table.read_bytes()) == list(range(12))
