"""Running a sweep's flights: a local process pool sized to the cores, or an existing Dask cluster.

Either way each flight runs whole in one worker (sweep.flight.run_flight) and the rows come back in
flight order, so the same config and seeds give the same table wherever it ran (but for the
wall-clock columns).
"""

from __future__ import annotations

import multiprocessing
import uuid
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed

from sim.errors import UserError
from sweep.flight import run_flight
from sweep.job import FlightJob
from sweep.table import Row

CLUSTER_CONNECT_TIMEOUT_S = 10.0
RowDone = Callable[[Row], None]


def run_local(jobs: Sequence[FlightJob], workers: int, on_row: RowDone) -> list[Row]:
    # spawn: a worker starts clean, whatever the parent imported (rerun, threads) before the pool.
    context = multiprocessing.get_context("spawn")
    rows: list[Row] = []
    with ProcessPoolExecutor(max_workers=max(1, min(workers, len(jobs))), mp_context=context) as pool:
        for future in as_completed([pool.submit(run_flight, job) for job in jobs]):
            rows.append(future.result())
            on_row(rows[-1])
    return _in_order(rows)


def run_cluster(address: str, jobs: Sequence[FlightJob], on_row: RowDone) -> list[Row]:
    """The flights as tasks on the Dask scheduler at `address` (its workers must have treehop installed)."""
    try:
        from distributed import Client
        from distributed import as_completed as completed
    except ImportError:
        raise UserError("--cluster runs on Dask distributed, which is not installed: pip install 'treehop[cluster]'")\
            from None
    try:
        client = Client(address, timeout=CLUSTER_CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise UserError(f"--cluster {address}: cannot reach a Dask scheduler there ({exc}): "
                        f"start one (dask scheduler) or give its address, e.g. tcp://host:8786") from None
    rows: list[Row] = []
    with client:
        # Keys unique to this sweep: two sweeps on one scheduler must not share (or reuse) each other's results.
        run_id = uuid.uuid4().hex[:8]
        futures = client.map(run_flight, list(jobs), key=[f"treehop-flight-{run_id}-{job.index}" for job in jobs])
        for future in completed(futures):
            rows.append(future.result())
            on_row(rows[-1])
    return _in_order(rows)


def _in_order(rows: list[Row]) -> list[Row]:
    return sorted(rows, key=_flight_number)


def _flight_number(row: Row) -> int:
    flight = row["flight"]
    if not isinstance(flight, int):
        raise TypeError(f"a row's flight number is {flight!r}")
    return flight
