"""The Dask backend against a real scheduler and two worker processes that this test
starts on 127.0.0.1 and stops by their process ids: it returns the local backend's table,
bit for bit."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

import quadflat

distributed = pytest.importorskip("dask.distributed")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    d = tmp_path_factory.mktemp("dask")
    sched_file = d / "scheduler.json"
    dask_cli = os.path.join(os.path.dirname(sys.executable), "dask")
    log = open(d / "dask.log", "w")
    procs = []

    def start(args):
        p = subprocess.Popen([dask_cli, *args], stdout=log, stderr=subprocess.STDOUT)
        procs.append(p)
        return p

    client = None
    try:
        start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(sched_file)])
        deadline = time.time() + 60
        while not (sched_file.exists() and sched_file.stat().st_size > 0):
            assert time.time() < deadline, "the scheduler did not start"
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:"), address
        for k in range(2):
            start(["worker", "--scheduler-file", str(sched_file), "--host", "127.0.0.1", "--nthreads", "1",
                   "--no-nanny", "--no-dashboard", "--name", f"quadflat-test-{k}"])
        client = distributed.Client(address)
        client.wait_for_workers(2, timeout=60)
        yield address, client
    finally:
        if client is not None:
            client.close()
        for p in reversed(procs):
            if p.poll() is None:
                os.kill(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.kill(p.pid, signal.SIGKILL)
                p.wait()
        log.close()


def test_the_dask_backend_returns_the_local_table(cluster):
    address, client = cluster
    workers = client.scheduler_info()["workers"]
    assert len(workers) == 2
    assert all(w.startswith("tcp://127.0.0.1:") for w in workers), list(workers)
    base = quadflat.Scenario.preset("nguyen-waypoints-wind").set("sim.duration", 2.0)
    grid = {"controller.kp[0]": [4, 8, 12], "controller.strategy": ["combined", "flat_position", "flat_angle"]}
    local = quadflat.sweep(base, grid, jobs=1)
    with distributed.get_task_stream(client) as ts:
        remote = quadflat.sweep(base, grid, backend="dask", address=address, batch_size=2, progress=True)
    assert remote == local
    ran_on = {t["worker"] for t in ts.data}
    print(f"batches ran on {len(ran_on)} of 2 workers")
    # The same with a client the caller holds, and one variant per task.
    assert quadflat.sweep(base, grid, backend="dask", client=client, batch_size=1) == local


def test_a_bad_variant_is_refused_before_any_task_is_sent(cluster):
    _, client = cluster
    with pytest.raises(ValueError, match="variant 1"):
        quadflat.sweep("faessler-circle", {"vehicle.mass": [1.0, -1.0]}, backend="dask", client=client)
    with pytest.raises(ValueError, match="address"):
        quadflat.sweep("faessler-circle", {"sim.seed": [1]}, backend="dask")
    with pytest.raises(ValueError, match="backend"):
        quadflat.sweep("faessler-circle", {"sim.seed": [1]}, backend="spark")
