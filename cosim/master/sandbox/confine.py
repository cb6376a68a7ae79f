"""Confining a forked child: the child's steps, the parent's hand-over, the child's record.

Call order (one :class:`Confinement` per child)::

    c = Confinement(policy)          # parent, before the fork: pipes, the refusal buffer
    pid = os.fork()
    child:  c.enter()                # TMPDIR, no capabilities, Landlock, the seccomp filter;
                                     # its listener handed to the parent; then the FMUs load
    parent: c.watch(pid, who)        # takes the listener, answers the filter's questions
            ...wait for the child...
            c.finish()               # the refusals; the scratch folder removed

In the child, :func:`record` and :func:`refusal_notices` say what the sidecar and the
run's notices say of the confinement.
"""
from __future__ import annotations

import json
import mmap
import os
import shutil
import tempfile

from cosim.master.errors import ConfigError
from . import bpf, kernel
from .watch import REFUSALS_BYTES, Watcher, read_refusals, refusal_text

_STATE: dict = {"policy": None, "buffer": None, "why_not": None}
_JANITORS: list = []


def unavailable() -> str | None:
    """Why this machine cannot confine a process (None: it can)."""
    if kernel.MACHINE not in ("x86_64", "aarch64"):
        return f"no sandbox on {kernel.MACHINE or 'this platform'} (Linux x86_64 and aarch64)"
    abi = kernel.landlock_abi()
    if abi < kernel.MIN_LANDLOCK_ABI:
        return (f"the kernel's Landlock ABI is {abi or 'absent'}, the sandbox needs "
                f"{kernel.MIN_LANDLOCK_ABI} (Linux 6.12 or later, landlock in lsm=)")
    if not kernel.seccomp_notify_available():
        return "the kernel has no seccomp user notification"
    return None


#: the mode of every run that leaves it at "auto" (a test suite run confined: on)
SANDBOX_ENV = "BUSCOSIM_SANDBOX"


def mode_of(settings) -> str:
    """``settings.mode``, or for "auto" the environment's ``BUSCOSIM_SANDBOX`` (on, off)."""
    value = os.environ.get(SANDBOX_ENV, "").strip().lower()
    return value if settings.mode == "auto" and value in ("on", "off") else settings.mode


#: why the FMUs of each --isolate choice but auto cannot be confined
UNCONFINED_ISOLATION = {
    "never": "--isolate never runs the FMUs in the master's process, which is not confined",
}


def decide(mode: str, foreign: bool, isolate: str = "auto") -> tuple[bool, str | None]:
    """Whether to confine a run: (confine, a notice when auto runs unconfined).

    ``foreign``: the run holds an FMU we did not build; ``isolate``: where its FMUs run
    (auto: a supervised process of their own, which can be confined). ``on`` that cannot be
    kept is a ConfigError.
    """
    if mode == "off" or (mode == "auto" and not foreign):
        return False, None
    why = UNCONFINED_ISOLATION.get(isolate) or unavailable()
    if why is None:
        return True, None
    if mode == "on":
        raise ConfigError(f"--sandbox on: {why}; use --isolate auto on a kernel with "
                          "Landlock, or --sandbox off")
    return False, f"the run is not confined ({why}): its FMUs run with your rights"


class Confinement:
    """One child's confinement (see the module's call order)."""

    def __init__(self, policy, fds=None):
        self.policy = policy
        if fds is None:                           # the parent, before the fork or spawn
            self._buffer_fd = os.memfd_create("buscosim_refusals", os.MFD_CLOEXEC)
            os.ftruncate(self._buffer_fd, REFUSALS_BYTES)
            self._fd_r, self._fd_w = os.pipe()    # child → parent: the listener's number
            self._ack_r, self._ack_w = os.pipe()  # parent → child: taken
        else:                                     # a spawned child: the fds it was given
            self._buffer_fd, self._fd_w, self._ack_r = fds
            self._fd_r = self._ack_w = -1
        self.buffer = mmap.mmap(self._buffer_fd, REFUSALS_BYTES)
        self.watcher = None
        self.failure = None

    def child_fds(self) -> list[int]:
        """The file descriptors a spawned child needs (``pass_fds``)."""
        return [self._buffer_fd, self._fd_w, self._ack_r]

    def child_text(self) -> str:
        """The policy and descriptors, for a spawned child's :meth:`in_spawned`."""
        return json.dumps({"policy": self.policy.to_json(), "fds": self.child_fds()})

    @classmethod
    def in_spawned(cls, text: str) -> "Confinement":
        """In a spawned child (a worker): the confinement its parent made."""
        data = json.loads(text)
        from .policy import Policy
        return cls(Policy.from_json(data["policy"]), tuple(data["fds"]))

    def enter(self) -> None:
        """In the child, before any FMU library is loaded and before it starts a thread:
        confine this process for good."""
        for fd in (self._fd_r, self._ack_w):
            if fd >= 0:
                os.close(fd)
        if self._fd_r < 0:                        # spawned: its parent may die before it
            _janitor(self.policy.scratch)
        try:
            listener = self._confine()
        except OSError as exc:
            os.write(self._fd_w, f"E{exc}".encode())
            raise ConfigError(f"the sandbox could not be set up: {exc}") from None
        os.write(self._fd_w, f"L{listener}".encode())
        os.read(self._ack_r, 1)                   # the parent holds its copy now
        os.close(listener)                        # never the FMU's to answer with
        for fd in (self._fd_w, self._ack_r):
            os.close(fd)
        _STATE.update(policy=self.policy, buffer=self.buffer, why_not=None)

    def _confine(self) -> int:
        p = self.policy
        os.environ["TMPDIR"] = p.scratch
        tempfile.tempdir = p.scratch
        kernel.no_new_privs()
        kernel.drop_capabilities()
        if p.settings.memory_mb is not None:     # soft and hard: it cannot be raised again
            import resource
            size = int(p.settings.memory_mb * 2 ** 20)
            resource.setrlimit(resource.RLIMIT_AS, (size, size))
        execute = kernel.FS_EXECUTE if p.settings.allow_exec else 0
        rights: dict = {}
        for paths, right in ((p.read, kernel.FS_READ | execute),
                             (p.write + (p.scratch,), kernel.FS_WRITE | execute),
                             (p.devices, kernel.FS_READ_FILE | kernel.FS_WRITE_FILE)):
            for path in paths:
                rights[path] = rights.get(path, 0) | right
        kernel.landlock_restrict(rights, [e.port for e in p.connect], kernel.landlock_abi())
        return kernel.install_filter(bpf.program(p.settings.allow_exec))

    def watch(self, pid: int, who) -> None:
        """In the parent after the fork or spawn: take the child's listener and answer it."""
        os.close(self._fd_w)
        os.close(self._ack_r)
        try:
            message = os.read(self._fd_r, 4096).decode()
            if message.startswith("L"):
                listener = kernel.pidfd_getfd(pid, int(message[1:]))
                self.watcher = Watcher(listener, self.policy, self.buffer, who)
            elif message:
                self.failure = message[1:]
        except OSError as exc:                    # the child died, or pidfd_getfd failed
            self.failure = str(exc)
        finally:
            try:
                os.write(self._ack_w, b"k")
            except OSError:                       # the child is gone
                pass
            for fd in (self._fd_r, self._ack_w):
                os.close(fd)

    def finish(self) -> list:
        """After the child ended: the refusals (dicts; :func:`refusal_text` words one), the
        scratch folder removed."""
        refusals = self.watcher.stop() if self.watcher is not None else []
        self.watcher = None
        shutil.rmtree(self.policy.scratch, ignore_errors=True)
        self.buffer.close()
        os.close(self._buffer_fd)
        return refusals


def _janitor(scratch: str) -> None:
    """A small unconfined process that removes ``scratch`` when this one has ended, however
    it ends (a confined process cannot remove its own scratch folder: that is a change of
    the folder above it, which it may not write): ``sh`` reading a pipe whose only writer is
    this process until it closes, then ``rm -rf``. It holds nothing else of this process's."""
    import subprocess
    r, w = os.pipe()
    _JANITORS.append(subprocess.Popen(      # kept: it outlives this process, unwaited
        ["/bin/sh", "-c", 'cat >/dev/null; rm -rf -- "$0"', scratch], stdin=r,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True))                      # no Ctrl-C of the terminal's group
    os.close(r)                                       # (close_fds: it holds nothing else)
    os.set_inheritable(w, False)                      # the FMU's own programs do not hold it


def record() -> dict:
    """This process's confinement for the sidecar (``{"confined": False}`` when none), and
    its confined workers' (``--isolate always``)."""
    policy = _STATE["policy"]
    workers = {"workers": dict(_WORKERS)} if _WORKERS else {}
    if policy is None:
        return {"confined": False, **({"why": _STATE["why_not"]} if _STATE["why_not"] else {}),
                **workers}
    return {**policy.record(), "refused": refusal_notices(), **workers}


def refusal_notices() -> list[str]:
    """What the sandbox refused this process and its workers so far, one sentence per kind
    of attempt."""
    own = [] if _STATE["buffer"] is None else \
        [refusal_text(r) for r in read_refusals(_STATE["buffer"])]
    return own + [t for w in _WORKERS.values() for t in w["refused"]]


#: the confined workers of this process's current run: instance -> record
_WORKERS: dict = {}


def worker_ended(instance: str, policy, refusals: list) -> None:
    """A confined worker of this process ended: its record and refusals join the run's."""
    _WORKERS[instance] = {**policy.record(), "refused": [refusal_text(r) for r in refusals]}


def new_run() -> None:
    """A run starts in this process: the workers of an earlier one are forgotten."""
    _WORKERS.clear()


def sandbox_notices(failed: bool) -> list[str]:
    """The run's notices of the sandbox: each refusal, and for a failed run of a confined
    process the sandbox named as a possible cause, with the options that lift it."""
    notices = refusal_notices()
    if failed and (confined() or _WORKERS):
        limit = _STATE["policy"].settings.memory_mb if confined() else None
        notices.append(POSSIBLE_CAUSE + (f"; its address space is limited to {limit:g} MiB "
                                         "(--sandbox-memory-mb)" if limit else ""))
    return notices


#: said of a confined run that failed: a refused open is not named by the kernel
POSSIBLE_CAUSE = ("the run's process was confined by the sandbox: an FMU that needs files "
                  "outside its folder and the run's may fail for that; allow them with "
                  "--sandbox-allow-read PATH or --sandbox-allow-write PATH, or run with "
                  "--sandbox off")


def confined() -> bool:
    return _STATE["policy"] is not None


def not_confined(why: str | None) -> None:
    """Say, in this process's record, why its run is not confined."""
    _STATE.update(policy=None, buffer=None, why_not=why)
