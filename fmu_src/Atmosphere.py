"""Atmosphere FMU: density and its gradient at a geometric altitude."""

from _slave_base import SlaveBase, pin_namespace

from tethersat.fmu.models.atmosphere import AtmosphereModel

pin_namespace(globals())  # see _slave_base.pin_namespace: pythonfmu 0.7.0 workaround


class Atmosphere(SlaveBase):
    model_class = AtmosphereModel
    fmu_name = "Atmosphere"

    def refresh(self):
        # the outputs follow the inputs at once, computed when read: a host that sets the
        # altitude, latitude and longitude one by one costs one NRLMSIS evaluation, not three
        self.model.evaluate()
