"""TetherSat FMU: a tethered subsatellite below an orbiter (de Matteis & de Socio)."""
from pythonfmu.default_experiment import DefaultExperiment

from _slave_base import SlaveBase, pin_namespace
from tethersat.fmu.interface import TetherSatModel

pin_namespace(globals())   # see _slave_base.pin_namespace: pythonfmu 0.7.0 workaround


class TetherSat(SlaveBase):
    model_class = TetherSatModel
    description = ("Tethered subsatellite on a massless elastic tether below an orbiter in a "
                   "slightly eccentric, inclined orbit, with drag in a rotating US76 atmosphere "
                   "over an oblate Earth (de Matteis & de Socio, Eqs. 1-8 and 17-24). SI units.")
    # 11 orbits of the default orbit (R0 = 6577.9 km), sampled every 10 s
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=58402.92062713536,
                                           step_size=10.0)
