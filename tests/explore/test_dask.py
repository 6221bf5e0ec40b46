"""Sweeps on real Dask processes (scheduler and workers on 127.0.0.1), one of them killed mid-sweep."""

import functools
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")
xr = pytest.importorskip("xarray")

from pmstiff import Design
from pmstiff.explore.sweep import UPR_PRU, Evaluator, plan, sweep

pytestmark = pytest.mark.dask

DASK = Path(sys.executable).with_name("dask")
SRC = Path(__file__).resolve().parents[2] / "src"
W = np.array([100.0, 50.0, 100.0, 20.0, 100.0, 10.0])
DESIGNS = [Design(), Design(l1=0.2, l2=0.35, l=0.62, d=0.04, name="narrow")]
Z = np.linspace(0.45, 0.75, 6)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A `dask scheduler` and `dask worker` processes on loopback; every one killed by close()."""

    def __init__(self, logs: Path):
        self.logs = logs
        self.procs: dict[str, subprocess.Popen] = {}
        self.port = _free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.env = dict(os.environ, NUMBA_NUM_THREADS="1",
                        PYTHONPATH=os.pathsep.join([str(SRC), str(SRC.parent)]
                                                   + [p for p in [os.environ.get("PYTHONPATH")] if p]))

    def _spawn(self, name: str, args: list[str]) -> subprocess.Popen:
        log = open(self.logs / f"{name}.log", "wb")
        p = subprocess.Popen([str(DASK), *args], stdout=log, stderr=subprocess.STDOUT, env=self.env,
                             stdin=subprocess.DEVNULL)
        log.close()
        self.procs[name] = p
        return p

    def start(self, workers: int) -> "Cluster":
        self._spawn("scheduler", ["scheduler", "--host", "127.0.0.1", "--port", str(self.port),
                                  "--dashboard-address", "127.0.0.1:0", "--no-show"])
        for i in range(workers):
            self._spawn(f"worker{i}", ["worker", self.address, "--host", "127.0.0.1", "--nthreads", "1",
                                       "--no-nanny", "--no-dashboard", "--memory-limit", "0",
                                       "--death-timeout", "60", "--name", f"w{i}"])
        deadline = time.monotonic() + 60
        while True:                                  # the scheduler may not listen yet
            try:
                with distributed.Client(self.address, timeout=5) as c:
                    c.wait_for_workers(workers, timeout=max(1.0, deadline - time.monotonic()))
                    self.worker_pids = c.run(os.getpid)
                return self
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.3)

    def close(self) -> None:
        for p in self.procs.values():
            if p.poll() is None:
                p.kill()
        for p in self.procs.values():
            p.wait(timeout=30)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """One scheduler and two workers for the module (the last test kills one of them)."""
    c = Cluster(tmp_path_factory.mktemp("dask"))
    try:
        yield c.start(2)
    finally:
        c.close()
        assert all(p.poll() is not None for p in c.procs.values())


def test_tcp_and_local_clusters_give_the_in_process_bits(cluster):
    here = sweep(DESIGNS, Z, W, step_deg=10.0, task_poses=162)
    c = cluster
    there = sweep(DESIGNS, Z, W, step_deg=10.0, task_poses=162, scheduler=c.address)
    xr.testing.assert_identical(here, there)
    local = sweep(DESIGNS, Z[:2], W, step_deg=20.0, scheduler="local")
    xr.testing.assert_identical(sweep(DESIGNS, Z[:2], W, step_deg=20.0), local)


def test_a_worker_killed_mid_sweep_loses_and_duplicates_nothing(cluster, tmp_path):
    # Runs last in this module: it kills one of the module cluster's two workers.
    markers = tmp_path / "markers"
    markers.mkdir()
    slow = Evaluator("2UPR-2PRU (slow)", functools.partial(_slow(), str(markers), 0.3),
                     UPR_PRU.fields, UPR_PRU.digest)
    tasks = plan(len(DESIGNS), Z.size, 81, 81)
    assert len(tasks) == 12
    c = cluster
    victim_addr, victim_pid = sorted(c.worker_pids.items())[0]
    victim = next(p for p in c.procs.values() if p.pid == victim_pid)
    seen_at_kill = []

    def killer():
        deadline = time.monotonic() + 60
        while not any(markers.iterdir()) and time.monotonic() < deadline:
            time.sleep(0.02)
        seen_at_kill.extend(markers.iterdir())
        victim.kill()
    t = threading.Thread(target=killer)
    t.start()
    try:
        got = sweep(DESIGNS, Z, W, step_deg=10.0, task_poses=81, scheduler=c.address, evaluator=slow)
    finally:
        t.join()
    assert victim.poll() is not None                               # it really died
    assert 1 <= len(seen_at_kill) < len(tasks)                     # ... in the middle of the sweep
    done = [m.name for m in markers.iterdir()]
    survivor = [pid for pid in c.worker_pids.values() if pid != victim_pid][0]
    assert sum(n.startswith(f"{survivor}-") for n in done) >= len(tasks) // 2
    ref = sweep(DESIGNS, Z, W, step_deg=10.0, task_poses=81)
    xr.testing.assert_equal(got.drop_attrs(), ref.drop_attrs())    # every block once, in place
    assert np.array_equal(got.kappa.values, ref.kappa.values, equal_nan=True)


def _slow():
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from tests.support.slow_evaluator import slow_evaluate
    return slow_evaluate


def test_a_script_starting_the_local_cluster_outside_a_main_guard_is_told_so(tmp_path):
    """Python's spawn start method imports the script in each worker, which then starts a cluster of its
    own: distributed answers with two hundred lines of tracebacks; pmstiff names the guard."""
    script = tmp_path / "unguarded.py"
    script.write_text("from pmstiff import Design\nfrom pmstiff.explore import sweep\n"
                      "sweep([Design()], [0.6], [0, 0, -100, 0, 0, 0], step_deg=20.0, scheduler='local')\n")
    env = dict(os.environ, PYTHONPATH=str(SRC))
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=120,
                         cwd=tmp_path)
    assert run.returncode == 1
    last = run.stderr.strip().splitlines()[-1]
    assert last.startswith("pmstiff.errors.InputError: scheduler = 'local'")
    assert 'if __name__ == "__main__":' in last
