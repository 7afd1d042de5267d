"""Orbit FMU: the reference circular orbit and the orbiter's first-order relative ellipse."""
from pythonfmu.default_experiment import DefaultExperiment

from _slave_base import SlaveBase, pin_namespace
from tethersat.fmu.interface import OrbitModel

pin_namespace(globals())   # see _slave_base.pin_namespace: pythonfmu 0.7.0 workaround


class Orbit(SlaveBase):
    model_class = OrbitModel
    description = ("Reference orbit of radius R0 with eccentricity e0 and inclination i0: the "
                   "orbiter's offset from the reference circle to first order in e (Eq. 4 of de "
                   "Matteis & de Socio), its altitude over the WGS-84 ellipsoid. SI units.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5309.356420648669,
                                           step_size=10.0)
