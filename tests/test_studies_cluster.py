"""The Dask side of the sweeps: an unreachable scheduler, a scheduler without workers and
workers lost mid-sweep are one line each; nothing is written before the cluster answers;
Ctrl-C on a LocalCluster sweep is ``interrupted`` without a worker's traceback."""

import io
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from indindo.analysis.cli import main
from indindo.analysis.studies.cluster import (ClusterError, WorkerWatch, check_seconds, connect,
                                              wait_for_workers)
from indindo.analysis.studies.store import STORE_NAME
from indindo.analysis.studies.sweep import run_sweep
from indindo.analysis.studies.sweep_file import parse_sweep

# one case, 2 realisations, a 0.01 s horizon, two points
SPEC_TEXT = """
[sweep]
cases = ["light_model"]
reps = 2
seed = 3
duration = 0.01

[[factor]]
path = "observer.bandwidth_factor"
levels = [0.5, 1.0]
"""
SPEC = parse_sweep(SPEC_TEXT)
#: 40 tasks of one realisation (task_lanes=2): more than the worker runs before it is gone
MANY = parse_sweep(SPEC_TEXT.replace("reps = 2", "reps = 20"))


def _closed_port() -> str:
    """The address of a port on this machine that nothing listens on."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    return f"tcp://127.0.0.1:{port}"


@pytest.fixture(scope="module")
def no_workers():
    """A scheduler (in this process) with no worker."""
    from distributed import LocalCluster

    cluster = LocalCluster(n_workers=0, processes=False, dashboard_address=":0")
    yield cluster
    cluster.close()


# ------------------------------------------------------------------ options
@pytest.mark.parametrize("value", [0, -1, float("nan"), float("inf"), "x", True])
def test_seconds_that_are_not_a_positive_number_are_refused_naming_the_option(value):
    with pytest.raises(ValueError, match="^--wait-workers must be a number of seconds > 0"):
        check_seconds(value, "--wait-workers")


# ------------------------------------------------------------------ unreachable scheduler
def test_an_unreachable_scheduler_is_one_line_naming_address_and_option():
    address = _closed_port()
    with pytest.raises(ClusterError) as info:
        connect(address, connect_timeout=0.5)
    assert str(info.value) == (f"--scheduler: no Dask scheduler answers at {address!r} "
                               f"within 0.5 s (--connect-timeout)")


def test_an_unreachable_scheduler_gives_up_within_the_timeout():
    t0 = time.perf_counter()
    with pytest.raises(ClusterError):
        connect(_closed_port(), connect_timeout=0.5)
    assert time.perf_counter() - t0 < 10.0  # 0.5 s and Dask's retry back-off


def test_an_unreachable_scheduler_leaves_no_store(tmp_path):
    with pytest.raises(ClusterError):
        run_sweep(SPEC, tmp_path / "out", scheduler=_closed_port(), connect_timeout=0.5,
                  progress=False)
    assert not (tmp_path / "out" / STORE_NAME).exists()


def test_the_command_prints_one_error_line_and_exits_1(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC_TEXT)
    code = main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--scheduler",
                 _closed_port(), "--connect-timeout", "0.5"])
    err = capsys.readouterr().err.splitlines()
    assert (code, len(err), "--connect-timeout" in err[0]) == (1, 1, True)


# ------------------------------------------------------------------ no workers
def test_a_scheduler_without_workers_says_it_waits_naming_the_address(no_workers):
    from distributed import Client

    stream = io.StringIO()
    with Client(no_workers.scheduler_address) as client:
        with pytest.raises(ClusterError):
            wait_for_workers(client, 0.3, stream=stream)
    assert stream.getvalue() == (f"waiting for a worker of the Dask scheduler at "
                                 f"{no_workers.scheduler_address} (it has none; giving up "
                                 f"after 0.3 s, --wait-workers)\n")


def test_a_scheduler_without_workers_gives_up_in_one_line(no_workers):
    from distributed import Client

    with Client(no_workers.scheduler_address) as client:
        with pytest.raises(ClusterError) as info:
            wait_for_workers(client, 0.3, stream=io.StringIO())
    assert str(info.value) == (f"--wait-workers: no worker joined the Dask scheduler at "
                               f"{no_workers.scheduler_address} within 0.3 s")


def test_a_scheduler_without_workers_leaves_no_store(no_workers, tmp_path, capsys):
    with pytest.raises(ClusterError):
        run_sweep(SPEC, tmp_path / "out", scheduler=no_workers.scheduler_address,
                  wait_workers=0.3, progress=False)
    assert not (tmp_path / "out" / STORE_NAME).exists()


def test_the_watch_says_once_that_every_worker_is_gone(no_workers):
    from distributed import Client

    stream = io.StringIO()
    with Client(no_workers.scheduler_address) as client:
        watch = WorkerWatch(client, 60.0, stream=stream, interval=0.0)
        watch.check()
        watch.check()
    assert stream.getvalue().count("is gone") == 1


# ------------------------------------------------------------------ workers lost mid-sweep
def test_losing_every_worker_stops_the_sweep_keeping_what_finished(tmp_path, capsys):
    from distributed import LocalCluster

    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                           dashboard_address=":0")
    try:
        def lose_the_worker(_task):
            cluster.scale(0)

        with pytest.raises(ClusterError, match="every worker of the Dask scheduler at .* is "
                                               "gone and none came back within 1 s"):
            run_sweep(MANY, tmp_path, scheduler=cluster.scheduler_address, task_lanes=2,
                      wait_workers=1.0, progress=False, on_task=lose_the_worker)
    finally:
        cluster.close()
    import zarr

    group = zarr.open_group(str(tmp_path / STORE_NAME), mode="r")
    n_done = int(group["done"][...].sum())
    assert (0 < n_done < 40, bool(group.attrs["complete"])) == (True, False)


def test_a_sweep_whose_workers_were_lost_resumes_to_the_same_results(tmp_path, capsys):
    from distributed import LocalCluster

    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                           dashboard_address=":0")
    try:
        with pytest.raises(ClusterError):
            run_sweep(MANY, tmp_path, scheduler=cluster.scheduler_address, task_lanes=2,
                      wait_workers=1.0, progress=False,
                      on_task=lambda _task: cluster.scale(0))
    finally:
        cluster.close()
    resumed = run_sweep(MANY, tmp_path, workers=0, progress=False)
    fresh = run_sweep(MANY, workers=0, progress=False)
    assert resumed["rms_R"].equals(fresh["rms_R"])


# ------------------------------------------------------------------ Ctrl-C
def _some_task_stored(store) -> bool:
    import zarr

    try:
        return bool(zarr.open_group(str(store), mode="r")["done"][...].any())
    except Exception:  # not created yet
        return False


@pytest.mark.slow
def test_ctrl_c_on_a_local_cluster_sweep_is_interrupted_without_tracebacks(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC_TEXT.replace("reps = 2", "reps = 200").replace("0.01", "5.0"))
    child = subprocess.Popen(
        [sys.executable, "-m", "indindo.analysis.cli", "sweep", str(spec), "--out",
         str(tmp_path / "out"), "--workers", "1", "--task-lanes", "2"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    # the workers run: a checkpoint (every 5 s) holds a finished task
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not _some_task_stored(tmp_path / "out" / STORE_NAME):
        time.sleep(0.2)
    os.killpg(child.pid, signal.SIGINT)  # as a terminal's Ctrl-C: every process of the job
    _out, err = child.communicate(timeout=120)
    lines = [ln for ln in err.splitlines() if not ln.startswith(("sweep [", "note: "))]
    assert (child.returncode, lines, "Traceback" in err) == (130, ["interrupted"], False)
