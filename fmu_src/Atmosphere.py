"""Atmosphere FMU: density and its gradient at a geometric altitude."""
from pythonfmu.default_experiment import DefaultExperiment

from _slave_base import SlaveBase, pin_namespace
from tethersat.fmu.interface import AtmosphereModel

pin_namespace(globals())   # see _slave_base.pin_namespace: pythonfmu 0.7.0 workaround


class Atmosphere(SlaveBase):
    model_class = AtmosphereModel
    description = ("Atmospheric density rho(h) and d rho/dh: the U.S. Standard Atmosphere 1976 "
                   "(80-1000 km, ln rho a C2 spline through the standard's table) or an "
                   "exponential model. Direct feedthrough from altitude. SI units.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1.0)

    def on_set(self, name):
        self.model.evaluate()      # outputs follow the altitude input at once
