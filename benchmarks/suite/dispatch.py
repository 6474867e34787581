"""The suite's runs as Dask tasks: a LocalCluster by default, or a cluster you started.

``scheduler``: "" starts a ``LocalCluster`` on this machine (loopback only) with one
single-threaded worker process per core (``workers`` overrides the count); an address
(``tcp://host:8786``) connects to a running ``dask scheduler`` whose ``dask worker``s
each run one task at a time (``--nthreads 1``; the suite waits up to a minute for the
first to join); "serial" runs the tasks one after the other in this process, no Dask.
Every task is ``isolate.run_isolated``: a fresh, limited process per run, so which worker
runs a run changes nothing in its result (every planner is seeded). A task whose worker
died (Dask gives up after a few retries) becomes a "Crash" record; the suite goes on.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from benchmarks.suite.isolate import run_isolated
from benchmarks.suite.record import base_record
from benchmarks.suite.spec import RunSpec
from geometry.errors import InputError

SERIAL = "serial"
#: seconds to wait for a scheduler to answer, then for its first worker to join
CONNECT_TIMEOUT_S = 10.0
WORKER_TIMEOUT_S = 60.0

Record = dict[str, Any]


@contextmanager
def dask_client(scheduler: str, workers: int | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: to ``scheduler``'s address, or to a new LocalCluster
    (``scheduler`` "") of ``workers`` (default: the number of cores) single-threaded
    worker processes, closed on exit."""
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
        except OSError as exc:
            raise InputError(f"SCHEDULER: cannot reach {scheduler} ({exc})") from None
        with client:
            try:
                client.wait_for_workers(1, timeout=WORKER_TIMEOUT_S)
            except TimeoutError:
                raise InputError(
                    f"SCHEDULER: no worker joined {scheduler} within {WORKER_TIMEOUT_S:g} s"
                ) from None
            yield client
        return
    n = workers or os.cpu_count() or 1
    with (
        LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            memory_limit=0,  # each run limits its own process (RunSpec.memory_mb)
            silence_logs=logging.CRITICAL,  # no heartbeat tracebacks as the cluster closes
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def describe(client: Any) -> str:
    """ "N workers, T threads at ADDRESS" for the summary."""
    info = client.scheduler_info()
    workers = info.get("workers", {})
    threads = sum(int(w.get("nthreads", 0)) for w in workers.values())
    return f"{len(workers)} Dask workers, {threads} threads, scheduler {info.get('address')}"


def run_specs(
    specs: Sequence[RunSpec],
    scheduler: str = "",
    workers: int | None = None,
    on_record: Callable[[RunSpec, Record], None] | None = None,
) -> tuple[list[Record], str]:
    """Run every spec; return (records in the order of ``specs``, how they were run).
    ``on_record`` is called in the calling process as each run finishes."""
    done: dict[int, Record] = {}

    def finish(i: int, record: Record) -> None:
        done[i] = record
        if on_record is not None:
            on_record(specs[i], record)

    if scheduler == SERIAL:
        for i, spec in enumerate(specs):
            finish(i, run_isolated(spec.to_json()))
        return [done[i] for i in range(len(specs))], "serially, one run at a time"
    from distributed import as_completed

    with dask_client(scheduler, workers) as client:
        how = describe(client)
        futures = {
            client.submit(run_isolated, spec.to_json(), pure=False, priority=-i): i
            for i, spec in enumerate(specs)
        }
        for future in as_completed(futures):
            i = futures[future]
            try:
                record = future.result()
            except Exception as exc:  # noqa: BLE001 - a lost task is recorded, not fatal
                record = base_record(specs[i])
                record["error"] = f"Dask task failed: {type(exc).__name__}: {exc}"
            finish(i, record)
    return [done[i] for i in range(len(specs))], how


__all__ = ["SERIAL", "dask_client", "describe", "run_specs"]
