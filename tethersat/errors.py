"""The one error hierarchy of tethersat.

Every error a user can cause or meet derives from ``TetherSatError``, so a host (the CLI, an
FMU adapter, a sweep worker) can catch them all in one place and report the message as it is.
"""

import math


class TetherSatError(Exception):
    """Base class of every tethersat error."""


def number_text(x) -> str:
    """A number as a person writes it, the one form of every bound we print (messages, help,
    the FMUs' documentation and the C front's messages): 1e12, 3.141593, 7.292115e-5, 80000;
    float() of it is within 5e-7 of x.

    Args:
        x: a number.

    Returns:
        str: its text.
    """
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int) or not isinstance(x, float):
        return str(x)
    if not math.isfinite(x):
        return repr(x)
    if x.is_integer() and abs(x) < 1e6:
        return str(int(x))
    mantissa = repr(x).split("e")[0].lstrip("-").replace(".", "").strip("0")
    # an exact value in full, a computed one (pi) to 7 digits: within 5e-7 of itself
    p = len(mantissa) if len(mantissa) <= 8 else 7
    if 1e-3 <= abs(x) < 1e6:
        decimals = max(p - 1 - math.floor(math.log10(abs(x))), 0)
        text = f"{x:.{decimals}f}"
        return text.rstrip("0").rstrip(".") if "." in text else text
    mant, _, exp = f"{x:.{p - 1}e}".partition("e")
    return f"{mant.rstrip('0').rstrip('.') if '.' in mant else mant}e{int(exp)}"


def interval_text(low: float | None, high: float | None, low_open: bool = False) -> str:
    """A range as every message and document writes it: [lo, hi], (lo, hi], [lo, inf); None
    is unbounded.

    Args:
        low: the lower bound, or None.
        high: the upper bound, or None.
        low_open: the lower bound itself excluded.

    Returns:
        str: the interval's text.
    """
    lo = "-inf" if low is None else number_text(float(low))
    hi = "inf" if high is None else number_text(float(high))
    left = "(" if low_open or low is None or low == -math.inf else "["
    right = ")" if high is None or high == math.inf else "]"  # an interval holds no infinity
    return f"{left}{lo}, {hi}{right}"


class ParameterError(TetherSatError, ValueError):
    """A parameter is outside its allowed range; the message names it, its value and the range.

    A range error keeps its parts (``name``, ``value``, ``low``, ``high``, ``low_open``,
    ``unit``, ``note``), so that each surface can say it in its own words with
    ``renamed``: the CLI as ``--length-km ... km``, an FMU as ``l_u ... m``."""

    def __init__(
        self,
        message: str,
        *,
        name: str | None = None,
        value=None,
        low: float = 0.0,
        high: float = 0.0,
        low_open: bool = False,
        unit: str = "",
        note: str = "",
    ):
        super().__init__(message)
        self.name, self.value, self.low, self.high = name, value, low, high
        self.low_open, self.unit, self.note = low_open, unit, note
        self.index: int | None = None  # the failing point's position in a batch (ParamBatch)

    @classmethod
    def out_of_range(
        cls,
        name: str,
        value,
        low: float,
        high: float,
        *,
        low_open: bool = False,
        unit: str = "",
        note: str = "",
    ) -> "ParameterError":
        """The error of a value outside [lo, hi], as the schema words it: the name as the user wrote
        it, the value and the range with its unit."""
        unit_s = f" {unit}" if unit and unit != "1" else ""  # "1": dimensionless
        note_s = f" {note}" if note else ""
        rng = interval_text(low, high, low_open)
        text = f"{name} must be in {rng}{unit_s}{note_s}, got {value!r}"
        return cls(
            text,
            name=name,
            value=value,
            low=low,
            high=high,
            low_open=low_open,
            unit=unit,
            note=note,
        )

    def renamed(
        self, name: str, scale: float = 1.0, unit: str | None = None, value=None
    ) -> "ParameterError":
        """The same range error for a quantity ``scale`` times smaller under another name
        (an option in km for a field in m: scale 1e3), with the value as the user wrote it
        when given."""
        if self.name is None:
            return self
        if value is None:
            value = self.value
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                value = value / scale
        return ParameterError.out_of_range(
            name,
            value,
            self.low / scale,
            self.high / scale,
            low_open=self.low_open,
            unit=self.unit if unit is None else unit,
            note=self.note,
        )


class AtmosphereRangeError(TetherSatError, ValueError):
    """An altitude outside the atmosphere model's valid range was asked for (``altitude_m``,
    when known)."""

    altitude_m: float | None = None


class SimulationError(TetherSatError, RuntimeError):
    """A run could not go on (non-finite state, invalid input while stepping); in a batch,
    ``index`` is the failing point's position."""

    def __init__(self, message: str, *, index: int | None = None):
        super().__init__(message)
        self.index = index


class PhysicalEvent(SimulationError):
    """The physics ended the run: the subsatellite reached the atmosphere's floor, or left the
    model's range at the top. Not a failure: a result (``kind`` 'floor' or 'ceiling', the time
    [s] the state stays at, the altitude [m] it would have reached). An FMU answers it with
    fmi2Discard and fmi2Terminated true, so that no host retries the step."""

    def __init__(self, message: str, *, kind: str, time_s: float, altitude_m: float):
        super().__init__(message)
        self.kind, self.time_s, self.altitude_m = kind, float(time_s), float(altitude_m)


class ScenarioError(TetherSatError, ValueError):
    """A scenario or sweep file has problems; ``problems`` lists each with its file and key."""

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class Interrupted(KeyboardInterrupt):
    """A signal stopped the command (SIGINT, SIGTERM or SIGHUP, a closed terminal): it unwinds
    as Ctrl-C does (scratch removed, the output folder left INCOMPLETE, its lock released) and
    the CLI exits with 128 + the signal's number (130, 143, 129)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


# the signals this process received (the CLI's handler appends): a signal that arrived while an
# FMU's Python ran reaches the master as that FMU's failure, which then unwinds as the signal
received: list[int] = []


class BuildError(TetherSatError):
    """`tethersat build` failed: pythonfmu, the C front, the FMU's completion or the kernel's
    ahead-of-time compile; the message says which and what the tool said."""


class FMUError(TetherSatError, RuntimeError):
    """An FMU call failed during a co-simulation; the message names instance, call and time."""
