"""The Reel FMU's model: the closed-loop reel law from its parameters and inputs."""

from __future__ import annotations

from ...errors import ParameterError
from ...model.frame import (
    orbit_rate_rad_s,
)
from ...model.reel import (
    PHASE_NAMES,
    Plant,
    TensionLaw,
)
from ..tables import REEL_VARS
from .base import (
    ModelBase,
    typed,
    validate_values,
)


def reel_law(values: dict, tether: dict | None = None) -> TensionLaw:
    """The Reel FMU's law from its values (and a TetherSat's, for the reel's limits)."""
    t = tether or {}
    limits = {k: float(t[n]) for k, n in (("max_rate_m_s", "max_reel_rate"),
                                          ("min_length_m", "min_length")) if n in t}  # fmt: skip
    return TensionLaw(
        target_length_m=float(values["target_length"]),
        phase_rate_1_s=float(values["phase_rate"]),
        k_length=float(values["k_length"]),
        k_rate=float(values["k_rate"]),
        servo_time_s=float(values["servo_time"]),
        pitch_limit_rad=float(values["pitch_limit"]),
        control=bool(values["control"]),
        max_ramp_rate_m_s=float(values["max_ramp_rate"]),
        **limits,
    )


class ReelModel(ModelBase):
    """The Reel FMU: tethersat.model.reel.TensionLaw over TetherSat's outputs. The rate follows the
    inputs at once (direct feedthrough); the commanded length and the phase advance with each
    step, from the pitch at the step's end (the master steps TetherSat first)."""

    spec = REEL_VARS

    def __init__(self):
        super().__init__()
        self.law_state: dict | None = None
        self.plant: Plant | None = None  # from the fixed parameters, at initialization

    def _law(self) -> TensionLaw:
        return reel_law(self.values)

    def _plant(self) -> Plant:
        v = self.values
        return Plant(orbit_rate_rad_s(float(v["R0"])), float(v["m"]), float(v["EA"]))

    def initialize(self, start_time_s: float = 0.0, stop_time_s: float | None = None) -> None:
        """Build the reel law from the parameters and start it at the tether's length."""
        validate_values("Reel", self.values)
        v = self.values
        # the law reads the orbit rate, m and EA only: no SystemParams of the input length,
        # whose rules across parameters are TetherSat's to apply (a length the Reel declares
        # and TetherSat's R0 refuses is TetherSat's error, not the Reel's)
        self.plant = self._plant()
        self.law_state = self._law().start(float(v["unstretched_length"]))
        self.ready = True
        self.evaluate()

    def evaluate(self) -> None:
        """The outputs from the state and the inputs as they are now."""
        if self.law_state is None or self.plant is None:
            return
        v = self.values
        v["reel_rate"] = self._law().rate_m_s(
            self.law_state, self.plant, float(v["tension"]),
            float(v["unstretched_length"]), float(v["length_rate"]), float(v["pitch"]),
        )  # fmt: skip
        v["commanded_length"] = float(self.law_state["l_c"])
        v["phase"] = float(self.law_state["phase"])

    def step(self, t_s: float, dt_s: float) -> None:
        """Advance the law's phase over the step and publish the commanded rate."""
        assert self.law_state is not None, "step before initialize"  # the C front forbids it
        self.law_state = self._law().advance(self.law_state, dt_s, float(self.values["pitch"]))
        self.evaluate()

    def get_state(self) -> dict:
        """Everything that determines the future, for the FMU state."""
        d = super().get_state()
        d["law"] = None if self.law_state is None else dict(self.law_state)
        return d

    def set_state(self, d: dict) -> None:
        """Restore a state from get_state (checked field by field)."""
        super().set_state(d)
        law = d.get("law")
        if law is None:
            if self.ready:
                raise ParameterError("the state says ready but holds no controller state")
            self.law_state = None
            return
        phase = law.get("phase") if isinstance(law, dict) else None
        if phase not in PHASE_NAMES or isinstance(phase, bool):
            raise ParameterError(f"the state's controller phase must be one of "
                                 f"{sorted(PHASE_NAMES)}, got {phase!r}")  # fmt: skip
        l_c = typed(law, "l_c", float, "controller state")
        if not l_c > 0.0:
            raise ParameterError(f"the state's commanded length must be > 0, got {l_c!r}")
        validate_values("Reel", self.values)  # the fixed parameters the plant is made of
        self.law_state = {"l_c": l_c, "phase": int(phase)}
        self.plant = self._plant()
