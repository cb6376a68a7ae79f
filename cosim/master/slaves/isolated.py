"""Out-of-process slaves: an FMU in a worker process of its own, behind the Slave interface.

A crash of the FMU (a signal, an exit) or a call that does not return within the deadline
costs the worker, not the master: the call raises :class:`ModelError` naming the instance,
the FMI function and the time ("crashed with signal 11 in fmi2DoStep at t = 2.001 s"), the
worker is killed, and nothing more is called on it. One step is one round trip: the inputs
written since the last call travel with the doStep request, the outputs of the registered
reader come back with its answer (libcosim's proxy-fmu has the same idea).
"""
from __future__ import annotations

import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import time

from cosim.master.errors import ConfigError, FmuFileError, ModelError, UnsupportedFmuError
from .base import call_name, step_name

_HEADER = struct.Struct("<I")
#: deadline of an FMU call when the experiment gives none (--step-timeout)
DEFAULT_TIMEOUT_S = 60.0


def send(fh, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    fh.write(_HEADER.pack(len(data)) + data)
    fh.flush()


def _read_exact(fd: int, n: int, deadline: float | None, output=None) -> bytes:
    """``n`` bytes from ``fd``; meanwhile whatever the worker prints is drained into
    ``output`` (a :class:`FmuOutput`), so that an FMU that floods stdout never blocks."""
    chunks, got = [], 0
    fds = [fd] if output is None else [fd, output.fd]
    while got < n:
        wait = None if deadline is None else max(0.0, deadline - time.monotonic())
        ready, _, _ = select.select(fds, [], [], wait)
        if not ready:
            raise TimeoutError
        if output is not None and output.fd in ready:
            output.drain()
            if fd not in ready:
                continue
        chunk = os.read(fd, n - got)
        if not chunk:
            raise EOFError
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def receive(fd: int, deadline: float | None = None, output=None):
    (n,) = _HEADER.unpack(_read_exact(fd, _HEADER.size, deadline, output))
    return pickle.loads(_read_exact(fd, n, deadline, output))


class FmuOutput:
    """What an isolated FMU (and its worker) prints on stdout and stderr, as lines of the
    FMU's log: ``[stdout] text``, each cut at :attr:`LINE_CHARS`; the log keeps its last 200
    entries, so a flooding FMU costs bounded memory. ``sink(text)`` gets every line."""

    LINE_CHARS = 500

    def __init__(self, fd: int, log: list, sink=None):
        self.fd, self._log, self._sink, self._partial = fd, log, sink, b""
        os.set_blocking(fd, False)

    def drain(self) -> None:
        while True:
            try:
                data = os.read(self.fd, 65536)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                data = b""
            if not data:                        # the worker is gone: its last words
                if self._partial:
                    self._lines(self._partial + b"\n")
                return
            self._lines(self._partial + data)

    def _lines(self, data: bytes) -> None:
        *lines, self._partial = data.split(b"\n")
        self._partial = self._partial[-65536:]
        for raw in lines[-200:]:
            text = raw.decode("utf-8", "replace").rstrip()[:self.LINE_CHARS]
            if text:
                self._log.append(f"[stdout] {text}")
                if self._sink is not None:
                    self._sink(text)
        del self._log[:-200]


class RemoteSlave:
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

    def __init__(self, info, instance_name: str, timeout_s: float | None = 60.0):
        from .base import register
        self.info, self.name, self.timeout_s = info, instance_name, timeout_s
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
        worker's stdout, which is our stderr, and can never corrupt a reply."""
        req_r, req_w = os.pipe()
        rep_r, rep_w = os.pipe()
        try:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "cosim.master.slaves.isolated_worker", str(os.getpid()),
                 str(req_r), str(rep_w)], pass_fds=(req_r, rep_w), stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        except BaseException:
            for fd in (req_r, req_w, rep_r, rep_w):
                os.close(fd)
            raise
        os.close(req_r)
        os.close(rep_w)
        self._send_fh = os.fdopen(req_w, "wb")
        self._recv_fd = rep_r
        self._output = FmuOutput(self._proc.stdout.fileno(), self.log, self._sink_output)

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

    def _request(self, op: str, *args, what: str):
        if self.health == "fatal":
            raise ModelError(f"{self.name} ({self.info.path.name}): {what}: the worker is gone")
        pending, self._pending = self._pending, {}
        self._current = what
        try:
            send(self._send_fh, (op, args, pending))
            deadline = None if self.timeout_s is None else time.monotonic() + self.timeout_s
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
            how = (f"signal {-code} ({signal.Signals(-code).name})" if code < 0
                   else f"exit code {code}")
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
        def step(t, h):
            self.time = t
            status, outputs = self._request("step", t, h, self._reader_vrs,
                                            what=f"{step_name(self.info)}(t = {t:.6g} s, h = {h:.3g} s)")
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
                send(self._send_fh, ("exit", (), {}))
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
