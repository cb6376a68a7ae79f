"""Out-of-process slaves: an FMU in a worker process of its own, behind the Slave interface.

A crash of the FMU (a signal, an exit) or a call that does not return within the deadline
costs the worker, not the master: the call raises :class:`ModelError` naming the instance,
the FMI function and the time ("crashed with signal 11 in fmi2DoStep at t = 2.001 s"), the
worker is killed, and nothing more is called on it. One step is one round trip: the inputs
written since the last call travel with the doStep request, the outputs of the registered
reader come back with its answer (libcosim's proxy-fmu has the same idea) — in a
shared-memory channel (:mod:`.channel`, one futex hand-off each way) where the C helper
builds, else as pickles on the pipes.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time

from cosim.master.errors import ConfigError, FmuFileError, ModelError, UnsupportedFmuError
from .base import call_name, step_name
from .calls import signal_text
from . import channel as _channel
from .transport import FmuOutput, receive, send

#: deadline of an FMU call when the experiment gives none (--step-timeout)
DEFAULT_TIMEOUT_S = 60.0
#: the worker's sandbox, handed over in its environment (cosim.master.sandbox)
WORKER_SANDBOX_ENV = "BUSCOSIM_WORKER_SANDBOX"


class IsolatedSlave:
    """A :class:`cosim.master.slaves.contract.Slave` whose FMU runs in a worker process.

    Parameters
    ----------
    info : ModelInfo
    instance_name : str
    timeout_s : float or None
        Deadline of every call (None: wait for ever).
    """

    #: every call has a deadline of its own (the watchdog of in-process FMUs leaves it be)
    deadline_enforced = True

    def __init__(self, info, instance_name: str, timeout_s: float | None = 60.0,
                 confinement=None):
        from .base import register
        self.info, self.name, self.timeout_s = info, instance_name, timeout_s
        #: the worker's sandbox (cosim.master.sandbox.Confinement), or None
        self._confinement = confinement
        self.log: list[str] = []
        self.health = "ok"
        self.close_error = None
        self.time = None
        self._current = None               # the request waiting for its reply: its "what"
        register(self)
        self._pending: dict = {}           # vr -> value written since the last call
        self._reader_vrs: tuple = ()
        self._outputs = None               # outputs that came back with the last step
        self._start_worker()
        self._request("instantiate", info, instance_name, what=self._name("Instantiate"))

    def _start_worker(self) -> None:
        """The worker talks to us on two pipes of its own (file descriptors passed to it), not
        on stdin/stdout: an FMU that prints (many tools' FMUs log to stdout) writes to the
        worker's stdout, which is our stderr, and can never corrupt a reply; and, where the
        channel's helper builds, through a shared memory file (a memfd) for the steps."""
        req_r, req_w = os.pipe()
        rep_r, rep_w = os.pipe()
        lib, fds, self._ch = _channel.library(), [req_r, rep_w], None
        if not isinstance(lib, str):
            fds.append(os.memfd_create("buscosim_channel"))
            os.ftruncate(fds[2], _channel.CHANNEL_BYTES)
            self._ch_lib = lib
            self._ch_buf, self._ch, self._ch_words = _channel.open_channel(fds[2])
        env, held = None, self._confinement
        if held is not None:                   # the worker confines itself first thing
            env = {**os.environ, WORKER_SANDBOX_ENV: held.child_text()}
        try:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "cosim.master.slaves.isolated_worker", str(os.getpid()),
                 *map(str, fds)], pass_fds=fds + (held.child_fds() if held else []),
                stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                env=env)
        except BaseException:
            for fd in (req_w, rep_r, *fds):
                os.close(fd)
            raise
        for fd in fds:
            os.close(fd)
        if held is not None:
            held.watch(self._proc.pid, self._who)
        self._send_fh = os.fdopen(req_w, "wb")
        self._recv_fd = rep_r
        self._output = FmuOutput(self._proc.stdout.fileno(), self.log, self._sink_output)

    def _who(self) -> str:
        """The instance and the FMU call it is in, for the sandbox's refusals."""
        name = f"{self.name} ({self.info.path.name})"
        return f"{name}: {self._current}" if self._current else name

    def _release(self) -> None:
        """The worker has ended: its sandbox's refusals join the run's notices."""
        held, self._confinement = self._confinement, None
        if held is not None:
            from cosim.master.sandbox import worker_ended
            worker_ended(self.name, held.policy, held.finish())

    def _sink_output(self, text: str) -> None:
        from .base import LOG_SINK
        if LOG_SINK:
            LOG_SINK[0](self.name, "stdout", text)

    def _name(self, call: str) -> str:
        """The FMI function a request stands for, in the FMU's version (for messages)."""
        return call_name(self.info, call)

    # ------------------------------------------------------------------ transport
    def _kill(self) -> None:
        from cosim.master.model.archive import remove_extractions
        if self._proc.poll() is None:
            self._proc.kill()
        self._proc.wait()
        remove_extractions(self._proc.pid)     # what the killed worker could not remove
        self.health = "fatal"
        self._release()

    def _request(self, op: str, *args, what: str):
        pending, self._pending = self._pending, {}

        return self._transact(what, lambda: self._post((op, args, pending)), fast=False)

    def _post(self, message) -> None:
        """``message`` on the request pipe (rung through the channel, where the worker
        waits)."""
        send(self._send_fh, message)
        if self._ch is not None:
            self._ch.op = _channel.OP_PIPE
            self._ch_lib.ch_ring(self._ch_words[0])

    def _fast_step(self, t: float, h: float, what: str):
        """A step through the channel: (status, outputs)."""
        ch, pending, self._pending = self._ch, self._pending, {}
        n, refs = len(pending), self._reader_vrs
        ch.n_in, ch.n_out = n, len(refs)
        if n:
            ch.in_vr[:n], ch.in_value[:n] = list(pending), list(pending.values())
        if refs:
            ch.out_vr[:len(refs)] = refs
        ch.t, ch.h, ch.op = t, h, _channel.OP_STEP

        def post():
            self._ch_lib.ch_ring(self._ch_words[0])
        return self._transact(what, post, fast=True)

    def _await_channel(self, seen: int, deadline) -> bool:
        """Wait for the worker's reply word to move from ``seen``: True if the outputs are
        in the channel, False if the reply is on the pipe; TimeoutError, EOFError (gone)."""
        while self._ch_lib.ch_wait(self._ch_words[1], seen, _channel.SPIN_S, _channel.SLICE_S):
            if self._proc.poll() is not None:
                raise EOFError
            self._output.drain()
            if deadline is not None and time.monotonic() > deadline:
                raise TimeoutError
        return self._ch.result == _channel.REPLY_OUTPUTS

    def _transact(self, what: str, post, fast: bool):
        if self.health == "fatal":
            raise ModelError(f"{self.name} ({self.info.path.name}): {what}: the worker is gone")
        self._current = what
        try:
            seen = self._ch.reply if fast else None
            post()
            deadline = None if self.timeout_s is None else time.monotonic() + self.timeout_s
            if fast and self._await_channel(seen, deadline):
                n = self._ch.n_out
                return "ok", (list(self._ch.out_value[:n]) if n else None)
            reply = receive(self._recv_fd, deadline, self._output)
        except TimeoutError:
            self._kill()
            raise ModelError(f"{self.name} ({self.info.path.name}): {what}"
                             f"{self._at(what)} did not return within {self.timeout_s:g} s (the "
                             "FMU hangs; --step-timeout); its worker process was killed"
                             + self._said()) from None
        except KeyboardInterrupt:
            # Ctrl-C in the middle of a request: its reply may be half read, so this worker
            # can no longer be talked to; end it (close() then has nothing to free)
            self._kill()
            raise
        except (EOFError, BrokenPipeError, OSError):
            code = self._proc.wait()
            self._kill()                           # gone already: its extraction is removed
            how = signal_text(-code) if code < 0 else f"exit code {code}"
            raise ModelError(f"{self.name} ({self.info.path.name}): the FMU crashed with {how} in "
                             f"{what}{self._at(what)}; its worker process is gone"
                             + self._said()) from None
        finally:
            self._current = None
        kind, value, new_log, health = reply
        self._output.drain()
        if new_log:
            self.log += new_log
            del self.log[:-200]
            from .base import LOG_SINK
            for entry in new_log if LOG_SINK else ():
                LOG_SINK[0](self.name, *_status_and_text(entry))
        self.health = health
        if kind == "ok":
            return value
        if kind == "config":
            raise ConfigError(value)
        if kind == "fmu":
            self._kill()
            raise FmuFileError(value)
        raise ModelError(value)

    def _said(self) -> str:
        """The last lines the FMU printed or logged, for a failure message."""
        self._output.drain()
        tail = self.log_tail(3)
        return f"; FMU log: {tail}" if tail else ""

    def _at(self, what: str = "") -> str:
        return "" if self.time is None or "t =" in what else f" at t = {self.time:.6g} s"

    # ------------------------------------------------------------------ Slave interface
    def log_tail(self, n: int = 3) -> str:
        from .base import log_tail
        return log_tail(self.log, n)

    def call_in_progress(self) -> str | None:
        """The request waiting for the worker (its own deadline covers it)."""
        what = self._current
        return None if what is None else f"{self.name} ({self.info.path.name}): {what}"

    def native_functions(self):
        """None: the FMU's functions live in another process."""
        return None

    def declare_smooth_inputs(self, refs) -> None:
        """Not passed on: an isolated Model Exchange FMU restarts at every input change
        (correct, at the cost of a restart)."""

    def note_status(self, status: int) -> None:
        """The worker keeps the FMU's health and sends it with every reply."""

    def call_error(self, what: str, reason) -> ModelError:
        return ModelError(f"{self.name} ({self.info.path.name}): {what} failed: {reason}"
                          + self._said())

    def step_status(self, status: int, t: float, h: float) -> str:
        """Never reached: the stepping core does not call isolated FMUs."""
        raise self.call_error(f"{step_name(self.info)}(t = {t:.6g} s)", status)

    def get_state(self):
        raise UnsupportedFmuError(f"{self.name} ({self.info.path.name}): the state of an "
                                  "isolated FMU is not saved (it lives in its worker)")

    def set_state(self, state) -> None:
        self.get_state()

    def free_state(self, state) -> None:
        """Nothing to free: an isolated FMU's state is never saved."""

    def setup(self, start_time, stop_time=None, tolerance=None) -> None:
        self._request("setup", start_time, stop_time, tolerance,
                      what=self._name("SetupExperiment"))

    def enter_initialization(self) -> None:
        self._request("enter_initialization", what=self._name("EnterInitializationMode"))

    def exit_initialization(self) -> None:
        self._request("exit_initialization", what=self._name("ExitInitializationMode"))

    def real_writer(self, refs):
        refs = tuple(refs)

        def write(values):
            self._pending.update(zip(refs, values))
        return write

    def real_reader(self, refs):
        refs = tuple(refs)
        self._reader_vrs = refs

        def read():
            if self._outputs is not None and refs == self._reader_vrs:
                out, self._outputs = self._outputs, None
                return out
            return self.get_real(refs)
        return read

    def stepper(self):
        MAX_VALUES = _channel.MAX_VALUES

        def step(t, h):
            self.time = t
            what = f"{step_name(self.info)}(t = {t:.6g} s, h = {h:.3g} s)"
            if self._ch is not None and len(self._pending) <= MAX_VALUES and \
                    len(self._reader_vrs) <= MAX_VALUES:
                status, outputs = self._fast_step(t, h, what)
            else:
                status, outputs = self._request("step", t, h, self._reader_vrs, what=what)
            self._outputs = outputs
            return status
        return step

    def do_step(self, t, h) -> str:
        return self.stepper()(t, h)

    def get_real(self, refs):
        return self._request("get_real", tuple(refs), what=self._name("GetReal"))

    def set_real(self, refs, values) -> None:
        self._pending.update(zip(refs, values))

    def get_integer(self, refs):
        return self._request("get_integer", tuple(refs), what=self._name("GetInteger"))

    def get_boolean(self, refs):
        return self._request("get_boolean", tuple(refs), what=self._name("GetBoolean"))

    def get_string(self, refs):
        return self._request("get_string", tuple(refs), what=self._name("GetString"))

    def get_binary(self, refs):
        return self._request("get_binary", tuple(refs), what="fmi3GetBinary")

    def set_binary(self, refs, values) -> None:
        self._request("set_binary", tuple(refs), list(values), what="fmi3SetBinary")

    def stats(self) -> dict:
        try:
            return self._request("stats", what="solver statistics")
        except ModelError:
            return {}

    def set_integer(self, refs, values) -> None:
        self._request("set_integer", tuple(refs), list(values), what=self._name("SetInteger"))

    def set_boolean(self, refs, values) -> None:
        self._request("set_boolean", tuple(refs), list(values), what=self._name("SetBoolean"))

    def set_string(self, refs, values) -> None:
        self._request("set_string", tuple(refs), list(values), what=self._name("SetString"))

    def last_successful_time(self):
        try:
            return self._request("last_successful_time", what=self._name("GetRealStatus"))
        except ModelError:
            return None

    def close(self) -> None:
        """Free the instance as its state allows, end the worker; never raises (a call that
        hangs or crashes here is kept in ``close_error`` for the run's result)."""
        if self._proc.poll() is None and self.health not in ("fatal", "closed"):
            try:
                self._request("close", what=f"{self._name('Terminate')}/"
                              f"{self._name('FreeInstance')}")
                self._post(("exit", (), {}))
                self._proc.wait(timeout=5)
            except ModelError as exc:      # a hang or crash at the end: the run says so
                self.close_error = str(exc)
            except Exception:
                pass
        if self._proc.poll() is None:
            self._kill()
        try:
            self._send_fh.close()
            self._output.drain()
            self._proc.stdout.close()
        except OSError:
            pass
        if self._recv_fd is not None:
            os.close(self._recv_fd)
            self._recv_fd = None
        self._release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _status_and_text(entry: str) -> tuple[str, str]:
    """``"[warning] text"`` (a worker's log entry) -> ("warning", "text")."""
    if entry.startswith("[") and "] " in entry:
        status, text = entry[1:].split("] ", 1)
        return status, text
    return "info", entry
