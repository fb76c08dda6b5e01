"""Runs an `fsmc sweep` study on a Dask cluster (docs/sweeps.md).

The runs of the study are cut into shards (run ranges); each shard is one Dask task, which
runs the project's own runner on the worker:

    fsmc sweep STUDY --runs a..b --threads T --out <a directory of the worker>

and returns that directory's rows (runs.csv, traces.csv and study.id, the fingerprint of the
study and its FMUs). The driver keeps the rows of each shard once (under OUT/shards/) and
lets `fsmc sweep STUDY --out OUT --merge <the shard directories>` write the table, the
summary and the figures: the table is the one a local `fsmc sweep STUDY` writes, byte for byte,
because every run depends on the seed and its index alone.

A worker that dies mid-task (killed, out of memory) is replaced by its nanny and the task is
run again by Dask on a live worker, in a fresh directory: its rows are kept once, from the
attempt that finished. The fsmc process of a dead worker dies with it (PR_SET_PDEATHSIG).

The workers need the fsmc binary, the sweep file and its FMUs at the same paths as the
driver (a shared file system, or the same installation on every machine).

    python python/fsmc_dask_sweep.py studies/remus_autopilot.toml --out target/remus_dask
    python python/fsmc_dask_sweep.py STUDY --scheduler tcp://10.0.0.5:8786 --out OUT

Without --scheduler a LocalCluster of --workers processes (one thread each) is started.
"""

from __future__ import annotations

import argparse
import ctypes
import math
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_CLI = ROOT / "target" / "release" / "fsmc"
SHARD_FILES = ("runs.csv", "traces.csv", "study.id")


def count_runs(cli: pathlib.Path, study: pathlib.Path) -> int:
    """The number of runs of the study (the sweep file is checked by fsmc)."""
    done = subprocess.run(
        [str(cli), "sweep", str(study), "--count"], capture_output=True, text=True
    )
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip() or f"fsmc sweep --count exited {done.returncode}")
    return int(done.stdout.strip())


def shards(total: int, size: int) -> list[tuple[int, int]]:
    """Run ranges [a, b) of at most `size` runs covering 0..total."""
    return [(a, min(a + size, total)) for a in range(0, total, size)]


def _die_with_parent() -> None:
    # Linux: the fsmc process gets SIGKILL when the worker that started it dies, so that a
    # killed worker leaves no process behind that would keep computing.
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def run_shard(cli: str, study: str, start: int, end: int, threads: int = 1) -> dict[str, bytes]:
    """One Dask task: runs a..b with fsmc on this worker; returns the shard's files."""
    with tempfile.TemporaryDirectory(prefix=f"fsmc-shard-{start}-{end}-") as tmp:
        out = pathlib.Path(tmp) / "out"
        done = subprocess.run(
            [cli, "sweep", study, "--runs", f"{start}..{end}", "--threads", str(threads),
             "--out", str(out), "--no-progress"],
            capture_output=True,
            text=True,
            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
        )
        if done.returncode != 0:
            raise RuntimeError(
                f"fsmc sweep --runs {start}..{end} exited {done.returncode}: {done.stderr.strip()}"
            )
        return {name: (out / name).read_bytes() for name in SHARD_FILES}


def sweep(client, study, out, cli=DEFAULT_CLI, shard_size=None, threads=1, retries=3, log=print):
    """Runs the study on the cluster of `client` and writes OUT/table.csv, OUT/summary.md and
    the figures. Returns the path of the table."""
    import cloudpickle
    from dask.distributed import as_completed

    # The workers need not import this file: its functions travel by value.
    if __name__ != "__main__":
        cloudpickle.register_pickle_by_value(sys.modules[__name__])
    study = pathlib.Path(study).resolve()
    out = pathlib.Path(out).resolve()
    cli = pathlib.Path(cli).resolve()
    total = count_runs(cli, study)
    workers = max(1, len(client.scheduler_info().get("workers", {})))
    size = shard_size or max(1, math.ceil(total / (4 * workers)))
    ranges = shards(total, size)
    shard_root = out / "shards"
    shard_root.mkdir(parents=True, exist_ok=True)
    pending = []
    for a, b in ranges:
        directory = shard_root / f"{a}-{b}"
        # A shard kept by an earlier, interrupted driver is not computed again.
        if all((directory / n).is_file() for n in SHARD_FILES):
            continue
        pending.append((a, b))
    log(f"{total} runs in {len(ranges)} shards of up to {size} on {workers} workers "
        f"({len(ranges) - len(pending)} shards kept from before)")
    submitted = []
    for a, b in pending:
        future = client.submit(run_shard, str(cli), str(study), a, b, threads,
                               key=f"fsmc-shard-{a}-{b}-{os.getpid()}-{id(submitted)}",
                               pure=False, retries=retries)
        submitted.append((future, (a, b)))
    ranges_of = {future.key: r for future, r in submitted}
    done = 0
    for future in as_completed([f for f, _ in submitted]):
        a, b = ranges_of[future.key]
        files = future.result()
        directory = shard_root / f"{a}-{b}"
        partial = shard_root / f".{a}-{b}.partial"
        shutil.rmtree(partial, ignore_errors=True)
        partial.mkdir()
        for name, data in files.items():
            (partial / name).write_bytes(data)
        shutil.rmtree(directory, ignore_errors=True)
        partial.rename(directory)
        done += 1
        log(f"shard {a}..{b} done ({done} of {len(pending)})")
    merged = subprocess.run(
        [str(cli), "sweep", str(study), "--out", str(out), "--no-progress", "--merge",
         *[str(shard_root / f"{a}-{b}") for a, b in ranges]],
        capture_output=True, text=True,
    )
    if merged.returncode != 0:
        raise RuntimeError(f"fsmc sweep --merge: {merged.stderr.strip()}")
    log(merged.stdout.strip())
    return out / "table.csv"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("study", type=pathlib.Path, help="the sweep file")
    parser.add_argument("--out", type=pathlib.Path, required=True, help="the output directory")
    parser.add_argument("--scheduler", help="the address of a Dask scheduler (default: a LocalCluster)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="worker processes of the LocalCluster (default: one per core)")
    parser.add_argument("--shard-size", type=int, help="runs per task (default: a quarter of the runs per worker)")
    parser.add_argument("--threads", type=int, default=1, help="fsmc threads per task (default 1)")
    parser.add_argument("--fsmc", type=pathlib.Path, default=DEFAULT_CLI, help="the fsmc binary")
    args = parser.parse_args(argv)
    from dask.distributed import Client, LocalCluster

    if args.scheduler:
        client = Client(args.scheduler)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True)
        client = Client(cluster)
    try:
        table = sweep(client, args.study, args.out, cli=args.fsmc, shard_size=args.shard_size,
                      threads=args.threads)
        print(f"wrote {table}")
    except RuntimeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
