"""Bounds on the work one call may do: the same for `tethersat simulate`, scenario files, sweeps
and the FMUs, so that no value inside a declared range can make a run hang.

MIN_INTERNAL_STEP_S: the fastest motion of the model is the tether's elastic oscillation, with a
period of about 240 s for the paper's tethers (omega_e ~ 21.8 omega at 60 km, Sec. II). RK4 at
the default 5 s step is converged to ~1e-8 (benchmarks/bench_core.py). A step below 0.01 s would
only matter for elastic periods under ~0.1 s, which a massless tether of kilometres does not
describe (its own wave transit time is longer), so a smaller internal step is refused, not run.
"""

# RK4's step is bounded by the case's elastic mode: omega_el h at most this. RK4 is stable to
# omega h ~ 2.83; at 0.5 its amplitude error per step is (omega h)^6/144 ~ 1e-4 and its phase
# error (omega h)^5/120 ~ 3e-4 rad, so a 100 m tether's tension agrees with a 0.2 s run to
# ~0.1 % (tests/test_step.py). The paper's tethers (omega_el <= 0.05 rad/s) keep the 5 s step.
MAX_ELASTIC_PHASE_PER_STEP = 0.5
MIN_INTERNAL_STEP_S = 1e-2  # smallest RK4 step [s] (see above)
MAX_INTERNAL_STEP_S = 600.0  # largest RK4 step [s]: ~1/9 of an orbit at 200 km
MAX_STEPS_PER_ADVANCE = 1_000_000  # RK4 steps one FMU doStep (or one output step) may take
MAX_POINTS_PER_RUN = 10_000_000  # communication or output points of one run
MAX_ORBITS = 1000.0  # longest in-process run, in orbits of the reference circle
MAX_GRID_POINTS = 1_000_000  # points of one batched sweep (its arrays stay below ~1 GB)
MAX_FMU_GRID_POINTS = 100_000  # points of one fmu-mode sweep (a Dask task each)
# archives we unpack (an FMU, an SSP): ours unpack to ~0.6 MB in ~40 entries; these bounds refuse
# a zip bomb before a byte is written, and leave room for FMUs with large tables or binaries
MAX_ARCHIVE_BYTES = 100_000_000  # sum of the entries' uncompressed sizes
MAX_ARCHIVE_ENTRIES = 10_000
MAX_WORKERS = 64  # LocalCluster worker processes of one sweep (each ~100 MB): `--workers`
MAX_SCENARIO_BYTES = 1_000_000  # a scenario or sweep file (ours are ~2 kB); an SSP: an archive
KEEP_SAMPLES = (
    100_000  # rows a run keeps in memory for plots and summaries (tethersat.files.record)
)
