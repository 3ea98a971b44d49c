"""The Dask side of the sweeps: connecting, waiting for workers, noticing they are gone.

Every failure of the cluster is one line (a :class:`ClusterError`, which the command
line prints without a traceback), raised before anything is written when it happens at
the start:

- a scheduler that does not answer within ``connect_timeout`` seconds
  (``--connect-timeout``);
- a scheduler without workers: a line on stderr names its address and says how long the
  sweep waits (``--wait-workers``), then it gives up;
- every worker gone in the middle of a sweep: the same wait, then the sweep stops; what
  finished is in the store, and running the same command again resumes.

The sweeps' own ``LocalCluster`` has its worker processes ignore Ctrl-C (``dask_setup``,
a Dask preload, run by every worker as it starts, a restarted one too): the terminal
sends SIGINT to every process of the job, and each worker would print a
``KeyboardInterrupt`` traceback before the command's own ``interrupted``; the command
stops them itself when it ends.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time
from contextlib import contextmanager
from typing import Iterator

__all__ = ["DEFAULT_CONNECT_TIMEOUT", "DEFAULT_WAIT_WORKERS", "QUIET_CLUSTER", "ClusterError",
           "WorkerWatch", "check_seconds", "connect", "dask_setup", "local_cluster",
           "wait_for_workers"]

#: seconds to reach a scheduler before giving up (``--connect-timeout``)
DEFAULT_CONNECT_TIMEOUT = 5.0
#: seconds to wait for a first worker, or for one to come back (``--wait-workers``): a
#: cluster being started by hand or by a batch system has its workers within a minute
DEFAULT_WAIT_WORKERS = 60.0
#: Dask settings of the sweeps' own LocalCluster. The workers' statistical profiler samples
#: every thread each 10 ms (measured here: 17 % of the engine's CPU time on short tasks),
#: and the event-loop tick (20 ms) and the monitors (0.1 s and 0.5 s) cost an idle worker
#: 2.1 % of a core and the scheduler 3.5 % (0.5 % and 0.8 % at 1 s): nobody reads them here
QUIET_CLUSTER = {"distributed.worker.profile.enabled": False,
                 "distributed.admin.tick.interval": "1s",
                 "distributed.admin.system-monitor.interval": "1s",
                 "distributed.worker.memory.monitor-interval": "1s"}


class ClusterError(RuntimeError):
    """The Dask cluster failed (unreachable, no workers, workers lost): one line."""


def check_seconds(value, option: str) -> float:
    """``value`` as a finite number of seconds > 0, else a one-line ValueError naming
    ``option``."""
    try:
        seconds = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{option} must be a number of seconds > 0, got {value!r}") from None
    if isinstance(value, bool) or not (seconds > 0 and seconds < float("inf")):
        raise ValueError(f"{option} must be a number of seconds > 0, got {value!r}")
    return seconds


def _say(stream, text: str) -> None:
    stream = stream or sys.stderr
    if stream.isatty():
        stream.write("\n")  # below a progress bar's line
    stream.write(text + "\n")
    stream.flush()


def connect(scheduler: str, connect_timeout: float = DEFAULT_CONNECT_TIMEOUT):
    """A ``distributed.Client`` of the scheduler at ``scheduler``.

    Raises
    ------
    ClusterError
        ``--scheduler: no Dask scheduler answers at 'tcp://...' within 5 s
        (--connect-timeout)``, or the address is not one Dask can read.
    """
    from distributed import Client

    seconds = check_seconds(connect_timeout, "--connect-timeout")
    try:
        return Client(scheduler, timeout=seconds)
    except (OSError, TimeoutError):
        raise ClusterError(f"--scheduler: no Dask scheduler answers at {scheduler!r} within "
                           f"{seconds:g} s (--connect-timeout)") from None
    except ValueError as exc:  # an address Dask cannot parse
        raise ClusterError(f"--scheduler: {scheduler!r} is not a Dask scheduler address "
                           f"(tcp://host:8786): {' '.join(str(exc).split())}") from None


def _alive(client, among: frozenset[str] | None = None) -> int:
    """The workers of the client's scheduler (among ``among``, when given)."""
    workers = client.nthreads()
    return len(workers if among is None else among & set(workers))


def wait_for_workers(client, wait_workers: float = DEFAULT_WAIT_WORKERS, *,
                     stream=None) -> int:
    """Return the scheduler's number of workers once it has one; while it has none, a
    line on ``stream`` (stderr) says so, naming the address, and after ``wait_workers``
    seconds it gives up.

    Raises
    ------
    ClusterError
        ``--wait-workers: no worker joined the Dask scheduler at tcp://... within 60 s``.
    """
    seconds = check_seconds(wait_workers, "--wait-workers")
    n = _alive(client)
    if n:
        return n
    address = client.scheduler.address
    _say(stream, f"waiting for a worker of the Dask scheduler at {address} (it has none; "
                 f"giving up after {seconds:g} s, --wait-workers)")
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        time.sleep(min(0.2, max(0.0, deadline - time.monotonic())))
        n = _alive(client)
        if n:
            return n
    raise ClusterError(f"--wait-workers: no worker joined the Dask scheduler at {address} "
                       f"within {seconds:g} s")


class WorkerWatch:
    """Notices, while tasks are pending, that the cluster has no worker left to run them.

    ``check()`` (call it while waiting; it asks the scheduler at most every
    ``interval`` seconds) prints a line when the last worker is gone, and raises a
    :class:`ClusterError` when none came back within ``wait_workers`` seconds.
    """

    def __init__(self, client, wait_workers: float = DEFAULT_WAIT_WORKERS, *,
                 among=None, stream=None, interval: float = 1.0):
        self.client, self.stream, self.interval = client, stream, interval
        self.wait = check_seconds(wait_workers, "--wait-workers")
        self.among = None if among is None else frozenset(among)
        self.address = client.scheduler.address
        self._next = 0.0
        self._gone_since: float | None = None

    def check(self) -> None:
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + self.interval
        if _alive(self.client, self.among):
            if self._gone_since is not None:
                _say(self.stream, f"a worker of the Dask scheduler at {self.address} is back")
            self._gone_since = None
            return
        if self._gone_since is None:
            self._gone_since = now
            _say(self.stream, f"every worker of the Dask scheduler at {self.address} is gone; "
                              f"waiting up to {self.wait:g} s for one (--wait-workers)")
        elif now - self._gone_since >= self.wait:
            raise ClusterError(f"every worker of the Dask scheduler at {self.address} is gone "
                               f"and none came back within {self.wait:g} s (--wait-workers)")


@contextmanager
def _sigint_ignored() -> Iterator[None]:
    """SIGINT ignored in this process while the block runs (set from the main thread only;
    elsewhere nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def dask_setup(worker) -> None:
    """Run by every worker process of the sweeps' LocalCluster as it starts (a Dask
    preload, restarted workers too): Ctrl-C ignored, the command stops the workers."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextmanager
def local_cluster(workers: int | None = None) -> Iterator:
    """A client of a new ``LocalCluster`` of ``workers`` processes (default one per core)
    of one thread each, its workers deaf to Ctrl-C; closed quietly on exit."""
    import dask
    from distributed import Client, LocalCluster

    n = (os.cpu_count() or 1) if workers is None else int(workers)
    with dask.config.set(QUIET_CLUSTER):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL,
                               preload=[__name__])
        client = Client(cluster)
    try:
        yield client
    finally:
        with _sigint_ignored():  # a second Ctrl-C does not break the closing
            _close_quietly(client, cluster)


def _close_quietly(client, cluster) -> None:
    """Close the client and the cluster, the scheduler's and nannies' farewells silenced."""
    names = ("distributed", "distributed.nanny", "distributed.scheduler", "distributed.core",
             "distributed.worker", "distributed.client", "tornado", "asyncio")
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL)
    try:
        client.close()
        cluster.close()
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)
