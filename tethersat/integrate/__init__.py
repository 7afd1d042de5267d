"""Running the equations: the one backend rule, one run, many runs, events, the reference
integrator."""
