"""What the runs and the equations say: linear and Floquet stability, the first order in
the eccentricity, the verdict, a run's figures and the paper's reproduction."""
