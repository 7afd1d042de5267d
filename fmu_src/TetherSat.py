"""TetherSat FMU: a tethered subsatellite below an orbiter (de Matteis & de Socio)."""

from _slave_base import SlaveBase, pin_namespace

from tethersat.fmu.models.tethersat import ORBITER_INPUTS, TetherSatModel

pin_namespace(globals())  # see _slave_base.pin_namespace: pythonfmu 0.7.0 workaround


class TetherSat(SlaveBase):
    model_class = TetherSatModel
    fmu_name = "TetherSat"

    def on_set(self, name):
        if name in ("e", "i", "u_B", "v_B", *ORBITER_INPUTS):
            self.model.orbit_changed(name)  # direct feedthrough, as declared
        elif name == "reel_rate":
            self.model.reel_changed()
