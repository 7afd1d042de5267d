"""FMU sweeps on a Dask cluster: the scheduler checked, the client, the run of every point."""

from __future__ import annotations

import contextlib
import re
from pathlib import Path

from ...errors import ScenarioError
from ...files.scratch import scratch
from ..scenario import ensure_built
from .metrics import fmu_point_metrics, linear_metrics
from .spec import DEPLOY_METRICS, LINEAR_METRICS, Sweep, params_of


def scheduler_problem(address: str) -> str | None:
    """Why ``address`` is not a Dask scheduler address (tcp://host:port, tls://host:port,
    inproc://..., or host:port), or None."""

    m = re.fullmatch(
        r"(?:(tcp|tls|ucx|ws|wss)://)?([A-Za-z0-9.\-]+|\[[0-9A-Fa-f:]+\]):(\d+)", address
    )
    if address.startswith("inproc://") and len(address) > 9:
        return None
    if m is None:
        return "not a scheduler address: expected tcp://HOST:PORT (or HOST:PORT)"
    if not 1 <= int(m.group(3)) <= 65535:
        return f"port {m.group(3)} is not in [1, 65535]"
    return None


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = 2, client=None):
    """``client`` if given, else a Client of the scheduler at ``scheduler``, else of a
    LocalCluster of ``workers`` single-threaded processes whose scratch space is removed
    afterwards; closed on exit when made here.

    Args:
        scheduler: a Dask scheduler's address, or None.
        workers: the workers of a LocalCluster.
        client: a Dask client to use as it is, or None.

    Returns:
        A context manager giving the Dask client.
    """
    from dask.distributed import Client, LocalCluster  # deferred: 0.4 s, Dask only

    if client is not None:
        yield client
        return
    if scheduler:
        with Client(scheduler) as cl:
            yield cl
        return
    with scratch("dask") as tmp:
        # one compiled-kernel thread per worker process: the processes are the parallelism
        cluster = LocalCluster(
            n_workers=workers or 2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            local_directory=str(tmp),
            env={"NUMBA_NUM_THREADS": "1"},
        )
        try:
            with Client(cluster) as cl:
                yield cl
        finally:
            cluster.close()


def run_fmu(
    sweep: Sweep, scheduler: str | None = None, workers: int = 2, progress=None, client=None
) -> list[dict]:
    """Every grid point as FMU co-simulations on a Dask cluster: ``client`` if given, else a
    scheduler at ``scheduler``, else a LocalCluster of ``workers`` processes.

    Args:
        sweep: the sweep.
        scheduler: a Dask scheduler's address, or None.
        workers: the workers of a LocalCluster.
        progress: called with (done, total) as points finish, or None.
        client: a Dask client to use, or None.

    Returns:
        list: one record (dict) per grid point: its values and its metrics.
    """
    from dask.distributed import as_completed  # deferred: 0.4 s, Dask runs only

    points = sweep.points()
    sim_metrics = [m for m in sweep.metrics if m in ("delta_z_m", "delta_y_ratio", *DEPLOY_METRICS)]
    ours = [c for c in sweep.scenario.system.components if c.ours is not None]
    if ours:  # into the build folder the scenario names them in
        ensure_built(Path(ours[0].fmu).parent, sorted({c.ours for c in ours}))
    fmus = {Path(c.fmu).name: Path(c.fmu).read_bytes() for c in sweep.scenario.system.components}
    results: list[dict] = [{} for _ in points]
    if sim_metrics:
        with dask_client(scheduler, workers, client) as cl:
            # the FMU files travel with the tasks (a worker writes them once): no shared disk
            # needed. (Scattered data was lost between two sweeps on one client, seen with
            # distributed 2026.11.)
            futures = {
                cl.submit(
                    fmu_point_metrics, sweep.scenario_at(pt), sim_metrics, fmus, pure=False
                ): j
                for j, pt in enumerate(points)
            }
            for done, fut in enumerate(as_completed(futures), start=1):
                results[futures[fut]] = fut.result()
                if progress is not None:
                    progress(done, len(points))
    errors = [f"grid point {pt}: {r['error']}" for pt, r in zip(points, results) if "error" in r]
    if errors:
        raise ScenarioError(errors)
    lin = [m for m in sweep.metrics if m in LINEAR_METRICS]
    if lin:
        vals = linear_metrics(sweep, points, params_of(sweep, points)[0])
        for j, r in enumerate(results):
            r.update({m: float(vals[m][j]) for m in lin})
    return [dict(pt, **{m: r[m] for m in sweep.metrics}) for pt, r in zip(points, results)]
