"""Sweeps: a scenario plus a grid over any of its parameters.

A sweep file is a scenario file with one more table:

    [sweep]
    mode = "batched"          # batched: the core, every grid point in one array pass
                              # fmu: one co-simulation per point, spread over a Dask cluster
    metrics = ["delta_y_ratio"]
    [sweep.grid]
    "tether.l_u" = { start = 55e3, stop = 105e3, num = 11 }    # or a list of values
    "tether.m" = [500.0, 1000.0]

The grid is the product of its axes, in file order. Figures of merit: ``delta_z_m`` (max
|z - z(0)| over the run [m], Fig. 9), ``delta_y_ratio`` (Delta y_e with the point's e over
Delta y with e = 0, Fig. 5), ``routh_discriminant`` and ``growth_rate_1_s`` (the linear
analysis of the circular equatorial case, Eq. 12), and for deployment and retrieval (fmu mode,
where a Reel FMU's law closes the loop) ``final_pitch_dev_rad`` (max |pitch| over the last
orbit), ``peak_tension_N`` and ``min_tension_N``.

In batched mode the scenario's TetherSat component (with the e and i it receives from an Orbit
component) defines the physics, integrated by the core with the embedded atmosphere; in fmu mode
the scenario runs as it is, FMUs and couplings included.

The package's modules: spec (the sweep file, checked, and its parameter points), batched (the
batched run and the linear metrics), metrics (a scenario's metrics at a grid point), cluster
(FMU sweeps on Dask), output (provenance, sweep.json and the files written).
"""
