"""What every in-process slave shares: the FMU log, status bookkeeping and error messages.

The FMI 2.0 and 3.0 status codes are the same numbers (ok 0, warning 1, discard 2,
error 3, fatal 4); ``health`` keeps the worst one seen, which decides what may still
be called (FMI 2.0.2 §2.1.3, FMI 3.0 §2.2.4): after error only freeing, after fatal
nothing.
"""
from __future__ import annotations

import threading
import weakref

from cosim.master.errors import ConfigError, FmuFileError, ModelError, UnsupportedFmuError
from cosim.master.model import pythonfmu_rules as pythonfmu
from .calls import CALLS, CODE, OTHER_CODE, STEP_CODE, code_of, new_record

STATUS = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal", 5: "pending"}
#: [callable(instance, status, message)] that also receives every FMU log message (--verbose;
#: set through :func:`send_fmu_log_to`)
LOG_SINK: list = []


def send_fmu_log_to(sink) -> None:
    """Every FMU log message of this process also to ``sink(instance, status, message)``
    (None: to the slaves' logs only)."""
    LOG_SINK[:] = [sink] if sink is not None else []
_INSTANTIATED: set = set()
#: thread ident -> weak references to the slaves made in that thread (for the watchdog)
_BY_THREAD: dict = {}


def register(slave) -> None:
    """Note ``slave`` as made in this thread: :func:`slaves_of_thread` finds it, also while
    its constructor is still in ``fmi2Instantiate``."""
    refs = [r for r in _BY_THREAD.get(threading.get_ident(), ()) if r() is not None]
    refs.append(weakref.ref(slave))
    _BY_THREAD[threading.get_ident()] = refs


def slaves_of_thread(ident: int) -> list:
    """The live slaves made in thread ``ident``, oldest first."""
    return [s for s in (r() for r in list(_BY_THREAD.get(ident, ()))) if s is not None]


def log_tail(log, n: int = 3) -> str:
    """The last ``n`` distinct messages of ``log``, oldest first, joined by `` | ``."""
    tail: list[str] = []
    for msg in reversed(log):
        if msg not in tail:
            tail.insert(0, msg)
            if len(tail) == n:
                break
    return " | ".join(tail)


def step_name(info) -> str:
    """The call a step is, for messages: fmi2DoStep, fmi3DoStep or the Model Exchange step."""
    if info.model_exchange:
        return "Model Exchange step (CVODE)"
    return "fmi3DoStep" if info.fmi3 else "fmi2DoStep"


#: FMI 2.0 names of the calls a slave makes, as FMI 3.0 calls them (families for types)
_FMI3_CALLS = {"SetupExperiment": "EnterInitializationMode", "GetReal": "GetFloat64",
               "SetReal": "SetFloat64", "GetInteger": "GetInt*", "SetInteger": "SetInt*",
               "GetBooleanStatus": "DoStep (terminateSimulation)",
               "GetRealStatus": "DoStep (lastSuccessfulTime)"}


def call_name(info, call: str) -> str:
    """``fmi2GetReal`` or ``fmi3GetFloat64``: the name of ``call`` in the FMU's version."""
    if info.fmi3:
        return "fmi3" + _FMI3_CALLS.get(call, call)
    return "fmi2" + call


def describe_call(name: str, info, code: int, t: float, h: float) -> str | None:
    """``joint (x.fmu): fmi2DoStep(t = 2 s, h = 0.001 s)`` for a call record, None for none."""
    if not code:
        return None
    text = (f"{step_name(info)}(t = {t:.6g} s, h = {h:.3g} s)" if code == STEP_CODE
            else call_name(info, CALLS[code]) if code != OTHER_CODE else "an FMU call")
    return f"{name} ({info.path.name}): {text}"


def claim_instance(info) -> None:
    """Refuse a second instance of an FMU that allows one per process; prepare the process."""
    key = (info.model_identifier, info.sha256)
    if info.once_per_process and key in _INSTANTIATED:
        raise UnsupportedFmuError(
            f"{info.path}: this FMU can be instantiated only once per process "
            f"({'PythonFMU' if info.made_by_pythonfmu else 'canBeInstantiatedOnlyOncePerProcess'}"
            "); run it in a new process")
    _INSTANTIATED.add(key)
    pythonfmu.before_instantiate(info)


class SlaveBase:
    """Log, status and call bookkeeping of one in-process FMU instance (``self._fmu`` is
    fmpy's object): the parts of :class:`cosim.master.slaves.contract.Slave` they share."""

    version_prefix = "fmi2"
    #: in process, nothing stops a call that does not return (the watchdog names it)
    deadline_enforced = False

    def _init_log(self, info, instance_name: str) -> None:
        self.info, self.name = info, instance_name
        self.log: list[str] = []
        self.health = "ok"           # worst status seen: ok, discard, error, fatal
        self.close_error = None
        self._instantiated = False
        self._in_call = new_record(instance_name)   # the call in progress (cosim.master.slaves.calls)
        register(self)

    def call_in_progress(self) -> str | None:
        """The FMU call running now (``joint (x.fmu): fmi2DoStep(t = 2 s, h = 0.001 s)``),
        or None: every call sets ``_in_call`` before it and clears it after."""
        rec = self._in_call
        return describe_call(self.name, self.info, rec.call, rec.t, rec.h)

    def native_functions(self):
        """None: the stepping core calls FMI 2.0 CS instances only (see :mod:`.fmi2`)."""
        return None

    def declare_smooth_inputs(self, refs) -> None:
        """Nothing to keep: a co-simulation FMU integrates inside its own step."""

    def last_successful_time(self) -> float | None:
        return None

    def get_binary(self, refs) -> list:
        raise UnsupportedFmuError(f"{self.name} ({self.info.path.name}): FMI "
                                  f"{self.info.fmi_version} has no Binary variables")

    def set_binary(self, refs, values) -> None:
        self.get_binary(refs)

    def _log_message(self, status: int, text: str) -> None:
        self.log.append(f"[{STATUS.get(status, status)}] {text}")
        del self.log[:-200]
        if LOG_SINK:
            LOG_SINK[0](self.name, STATUS.get(status, status), text)

    def call_error(self, what: str, reason) -> ModelError:
        """The ModelError of a failed call ``what`` (e.g. ``fmi2GetReal``): the instance,
        its file, the reason and the FMU's last log messages."""
        tail = self.log_tail(5)
        return ModelError(f"{self.name} ({self.info.path.name}): {what} failed: {reason}"
                          + (f"; FMU log: {tail}" if tail else ""))

    def log_tail(self, n: int = 3) -> str:
        """The last ``n`` distinct FMU log messages, oldest first, joined by `` | ``."""
        return log_tail(self.log, n)

    def _load_library(self, fmpy_class, unzip_dir: str | None = None):
        """fmpy's object for this instance (its library loaded: that runs the FMU's code
        too, so it is a call in progress); a library this platform cannot load is an FMU
        error naming its file (exit 2)."""
        from cosim.master.model.archive import extracted
        from cosim.master.model.info import PLATFORM_DIRS
        from .fmpy_classes import bound
        info = self.info
        claim_instance(info)
        self._in_call.call = CODE["Instantiate"]
        try:
            return bound(fmpy_class)(guid=info.guid,
                                     unzipDirectory=unzip_dir or extracted(info),
                                     modelIdentifier=info.model_identifier,
                                     instanceName=self.name)
        except Exception as exc:                # not a loadable library for this platform
            raise FmuFileError(f"{info.path}: cannot load binaries/"
                               f"{PLATFORM_DIRS.get(info.fmi_version, 'linux64')}/"
                               f"{info.model_identifier}.so ({exc})") from None
        finally:
            self._in_call.call = 0

    def _status_query(self, call: str, read, default):
        """``read()`` (an fmi2Get*Status of the FMU) as the call in progress ``call``;
        ``default`` if the FMU cannot say."""
        self._in_call.call = CODE[call]
        try:
            return read()
        except Exception:
            return default
        finally:
            self._in_call.call = 0

    def _call(self, method: str, *args, **kwargs):
        call = method[:1].upper() + method[1:]
        self._in_call.call = code_of(call)
        try:
            return getattr(self._fmu, method)(*args, **kwargs)
        except Exception as exc:
            self.note_status(getattr(exc, "status", 3))
            raise self.call_error(f"{self.version_prefix}{call}", exc) from None
        finally:
            self._in_call.call = 0

    def free_state(self, state) -> None:
        """fmi2/fmi3FreeFMUState of a state of get_state, where it is safe (see the contract);
        a failure to free leaves the state allocated, nothing else."""
        if self.health == "fatal" or not pythonfmu.may_free_state(self.info):
            return
        try:
            self._call("freeFMUState", state)
        except ModelError:
            pass

    def note_status(self, status: int) -> None:
        """Remember the worst status: after error only freeing, after fatal nothing is allowed."""
        rank = {2: "discard", 3: "error", 4: "fatal"}
        order = ("ok", "discard", "error", "fatal")
        if status in rank and order.index(rank[status]) > order.index(self.health):
            self.health = rank[status]

    def _exit_initialization(self) -> None:
        """Leave initialization; an FMU that refuses here rejects its start values (ConfigError)."""
        try:
            self._call("exitInitializationMode")
        except ModelError as exc:
            raise ConfigError(f"{exc} -- check the start values and parameters given to "
                              f"{self.name}") from None

    def close(self) -> None:
        """Terminate and free the instance as its state allows (FMI 2.0.2 §4.2.4, FMI 3.0
        §2.3.4): after fatal nothing more is called; after error the instance is freed without
        terminating; otherwise terminated, then freed. Errors are logged, not raised."""
        if self._instantiated:
            self._instantiated = False
            if self.health == "fatal":
                return
            try:
                if self.health != "error":
                    self._in_call.call = CODE["Terminate"]
                    self._fmu.terminate()
            except Exception as exc:   # an instance that failed may refuse to terminate
                self.log.append(f"[close] terminate: {exc}")
            self._in_call.call = CODE["FreeInstance"]
            self._free()
            self._in_call.call = 0

    def stats(self) -> dict:
        """Solver statistics of the instance (Model Exchange); empty for co-simulation."""
        return {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
