"""The pipe transport of per-call isolated FMUs: length-prefixed pickles, and what the
worker prints as lines of the FMU's log (:class:`FmuOutput`)."""
from __future__ import annotations

import os
import pickle
import select
import struct
import time

_HEADER = struct.Struct("<I")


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
