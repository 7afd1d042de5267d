"""The one error hierarchy of tethersat.

Every error a user can cause or meet derives from :class:`TetherSatError`, so a host (the CLI, an
FMU adapter, a sweep worker) can catch them all in one place and report the message as it is.
"""


class TetherSatError(Exception):
    """Base class of every tethersat error."""


class ParameterError(TetherSatError, ValueError):
    """A parameter is outside its allowed range; the message names it, its value and the range."""


class AtmosphereRangeError(TetherSatError, ValueError):
    """An altitude outside the atmosphere model's valid range was asked for."""


class SimulationError(TetherSatError, RuntimeError):
    """A run could not go on (non-finite state, invalid input while stepping); in a batch,
    ``index`` is the failing point's position."""

    def __init__(self, message: str, *, index: int | None = None):
        super().__init__(message)
        self.index = index


class ScenarioError(TetherSatError, ValueError):
    """A scenario or sweep file has problems; ``problems`` lists each with its file and key."""

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class FMUError(TetherSatError, RuntimeError):
    """An FMU call failed during a co-simulation; the message names instance, call and time."""
