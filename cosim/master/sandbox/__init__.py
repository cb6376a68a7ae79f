"""The sandbox: a process that runs FMUs we did not build, confined by the kernel.

Landlock (files: read beneath the FMUs' folders, the run's inputs, Python and the system's
libraries; write beneath the run's output folders and a private ``TMPDIR``; no TCP bind, TCP
connect only to allowed ports; signals and abstract UNIX sockets only within the confined
processes), a seccomp filter (:mod:`.bpf`: addresses, programs and other socket families
asked of the parent, which names each refusal, :mod:`.watch`; io_uring, mounts, modules and
the like refused), no capabilities and no new privileges. Settings and policy in
:mod:`.policy`, the child's steps and the parent's hand-over in :mod:`.confine`, the
kernel's calls in :mod:`.kernel`.
"""
from .confine import (POSSIBLE_CAUSE, Confinement, confined, decide, mode_of, not_confined, record, refusal_notices,
                      sandbox_notices, unavailable, worker_ended, new_run)
from .policy import MODES, Policy, SandboxSettings, parse_endpoint, resolve
from .watch import is_refusal, refusal_text

__all__ = ["POSSIBLE_CAUSE", "Confinement", "MODES", "Policy", "SandboxSettings", "confined", "decide", "mode_of",
           "not_confined", "parse_endpoint", "record", "is_refusal", "refusal_notices", "refusal_text",
           "resolve", "sandbox_notices", "unavailable", "worker_ended", "new_run"]
