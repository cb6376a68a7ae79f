"""Exception hierarchy of buscosim.

Every error the toolkit raises on purpose derives from :class:`CosimError` and
from the closest built-in, so callers can catch either. The CLI maps them to
exit codes: 2 config/FMU, 3 model, 4 output.
"""


class CosimError(Exception):
    """Base class of all buscosim errors."""


class ConfigError(CosimError, ValueError):
    """A user-supplied value, option or file content is invalid."""


class FmuFileError(CosimError, OSError):
    """An FMU file cannot be read or is unsafe to unpack."""


class UnsupportedFmuError(CosimError, ValueError):
    """The FMU is valid but not of a kind we can run (FMI version, kind, platform)."""


class SystemStructureError(ConfigError):
    """A system description is inconsistent (variables, causality, connections)."""


class ModelError(CosimError, RuntimeError):
    """A model failed while running (non-finite output, failed step)."""


class OutputError(CosimError, OSError):
    """A result file cannot be written."""


class TerminationRequested(CosimError):
    """An FMU asked to end the simulation (fmi2Terminated after discard, FMI 2.0.2 §4.2.3).

    Not a failure: the run ends cleanly at ``time_s`` with the FMU's ``message``.
    """

    def __init__(self, instance: str, time_s: float, message: str):
        super().__init__(f"{instance} requested termination at t = {time_s:.6g} s"
                         + (f": {message}" if message else ""))
        self.instance, self.time_s, self.message = instance, time_s, message
        #: every instance completed the step that ends at ``time_s``: its sample is valid
        self.step_complete = False


class BuscosimWarning(UserWarning):
    """What a run says that a caller must not miss (a joint whose torque convention is in
    doubt, an FMU that misbehaves without failing): the Python API warns with it, the
    command line prints it as ``warning:``."""
