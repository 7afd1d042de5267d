"""Co-simulation of FMUs: the master (the only place that imports fmpy), scenarios, SSP."""
