"""A batched sweep: every grid point by the kernel's batch, in-process or in Dask chunks, and
the linear analysis's metrics."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...errors import ScenarioError, SimulationError
from ...integrate.batch import simulate_batch
from ...model.atmosphere import default_us76
from ...model.reel import ReelProfile
from ...model.schema import BY_NAME
from ..run import scenario_atmosphere
from .cluster import dask_client
from .metrics import linear_metrics
from .spec import LINEAR_METRICS, Sweep, params_of

DASK_CHUNK_POINTS = 250  # points per Dask task in batched mode (one compiled pass each)


def batch_chunk(ps, kw) -> tuple:
    """On a worker: one compiled batched pass over ps; (delta_z_m, delta_y_e, steps)."""

    run = simulate_batch(ps, **kw)
    return run.delta_z_m, run.delta_y_e, run.trajectory_steps


def batched_runs(ps, kw, progress, scheduler, workers, client, reels=None):
    """(delta_z_m, delta_y_e, trajectory steps) of every point: one in-process pass on all
    cores, or chunks of DASK_CHUNK_POINTS on a Dask cluster when one is asked for. ``reels``:
    each point's tethersat.model.reel.ReelProfile (or None)."""

    if scheduler is None and workers is None and client is None:
        run = simulate_batch(ps, progress=progress, reels=reels, **kw)
        return run.delta_z_m, run.delta_y_e, run.trajectory_steps
    from dask.distributed import as_completed  # deferred: 0.4 s, Dask runs only

    starts = list(range(0, len(ps), DASK_CHUNK_POINTS))
    parts: dict[int, tuple] = {}
    with dask_client(scheduler, workers, client) as cl:
        futures = {
            cl.submit(
                batch_chunk,
                ps[a : a + DASK_CHUNK_POINTS],
                {**kw, "reels": None if reels is None else reels[a : a + DASK_CHUNK_POINTS]},
                pure=False,
            ): a
            for a in starts
        }
        for done, fut in enumerate(as_completed(futures), start=1):
            a = futures[fut]
            try:
                parts[a] = fut.result()
            except SimulationError as exc:  # the index within the chunk -> within the grid
                raise SimulationError(
                    str(exc), index=None if exc.index is None else a + exc.index
                ) from exc
            if progress is not None:
                progress(done, len(starts))
    ordered = [parts[a] for a in starts]
    return (
        np.concatenate([p[0] for p in ordered]),
        np.concatenate([p[1] for p in ordered]),
        sum(p[2] for p in ordered),
    )


def run_batched(
    sweep: Sweep, progress=None, scheduler=None, workers=None, client=None
) -> list[dict]:
    """Every grid point by the compiled batched core (see the module docstring): in-process on
    all cores, or in chunks over a Dask cluster (``client``, ``scheduler`` or a LocalCluster
    of ``workers``).

    Args:
        sweep: the sweep.
        progress: called with (done, total) as chunks finish, or None.
        scheduler: a Dask scheduler's address, or None.
        workers: the workers of a LocalCluster, or None (in-process).
        client: a Dask client to use, or None.

    Returns:
        list: one record (dict) per grid point: its values and its metrics.
    """
    points = sweep.points()
    ps, dy0s = params_of(sweep, points)
    if len(dy0s) != 1:
        raise ScenarioError([f"{sweep.path}: batched mode needs one dy0 for all points"])
    dy0 = dy0s.pop()
    sc = sweep.scenario
    step = BY_NAME["internal_step_s"]
    internal = float(sc.component(sc.tether).parameters.get(step.fmu["TetherSat"][0], step.default))
    out: dict[str, Any] = {}
    if {"delta_z_m", "delta_y_ratio"} & set(sweep.metrics):
        ps = list(ps)  # the simulations take SystemParams
        if scenario_atmosphere(sc, ps[0]) is not default_us76():
            raise ScenarioError(
                [
                    f"{sweep.path}: batched mode simulates in US76 only; run delta_z_m and "
                    f"delta_y_ratio in another atmosphere with --mode fmu"
                ]
            )
        kw = dict(
            duration_s=sc.stop_s,
            output_step_s=sc.step_s,
            internal_step_s=internal,
            perturbation_m=dy0,
        )
        where_ = (scheduler, workers, client)
        reels = _reels_of(sweep, points)
        try:
            dz, dye, steps = batched_runs(ps, kw, progress, *where_, reels=reels)
            if "delta_y_ratio" in sweep.metrics:
                circ = [p.with_(eccentricity=0.0) for p in ps]
                out["delta_y_ratio"] = dye / batched_runs(circ, kw, None, *where_, reels)[1]
        except SimulationError as exc:  # name the grid point, not only its index
            j = exc.index
            where = f"grid point {points[j]}" if j is not None else "a grid point"
            raise ScenarioError([f"{sweep.path}: {where}: {exc}"]) from exc
        out["delta_z_m"] = dz
        out["_trajectory_steps"] = steps
    if set(LINEAR_METRICS) & set(sweep.metrics):
        out.update(linear_metrics(sweep, points, ps))
    columns = [np.asarray(out[m], dtype=float).tolist() for m in sweep.metrics]
    for pt, row in zip(points, zip(*columns)):  # the records: each point with its metrics
        pt.update(zip(sweep.metrics, row))
    return points


def _reels_of(sweep: Sweep, points) -> list | None:
    """Each point's reel, held over the run (the tether's reel_rate with its max_reel_rate and
    min_length), or None when no point moves its tether."""

    tether = sweep.scenario.tether
    out = []
    for pt in points:
        v = sweep.scenario_at(pt).component(tether).parameters
        rate = float(v.get("reel_rate", 0.0))
        top = float(v.get("max_reel_rate", BY_NAME["max_reel_rate_m_s"].default))
        low = float(v.get("min_length", BY_NAME["min_length_m"].default))
        out.append(ReelProfile(rate_m_s=rate, max_rate_m_s=top, min_length_m=low) if rate else None)
    return out if any(out) else None
