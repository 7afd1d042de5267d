"""Orbit FMU: the reference circular orbit and the orbiter's first-order relative ellipse."""

from _slave_base import SlaveBase, pin_namespace

from tethersat.fmu.models.orbit import OrbitModel

pin_namespace(globals())  # see _slave_base.pin_namespace: pythonfmu 0.7.0 workaround


class Orbit(SlaveBase):
    model_class = OrbitModel
    fmu_name = "Orbit"
