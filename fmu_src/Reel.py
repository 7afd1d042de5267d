"""Reel FMU: a deployment and retrieval controller for TetherSat (Rupp's tension law)."""

from _slave_base import SlaveBase, pin_namespace

from tethersat.fmu.models.reel import ReelModel
from tethersat.fmu.tables import REEL_INPUTS

pin_namespace(globals())  # see _slave_base.pin_namespace: pythonfmu 0.7.0 workaround


class Reel(SlaveBase):
    model_class = ReelModel
    fmu_name = "Reel"

    def on_set(self, name):
        if name in REEL_INPUTS:
            self.model.evaluate()  # direct feedthrough, as declared
