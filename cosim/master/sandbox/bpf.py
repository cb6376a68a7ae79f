"""The seccomp filter of a confined process, in classic BPF.

What it does with each system call (the rest is allowed; Landlock rules files, TCP ports and
signals):

- **asked of the parent** (user notification; :mod:`.watch` decides and names it):
  ``connect``, ``bind``, ``sendto``, ``sendmsg``, ``sendmmsg`` (addresses), ``execve`` and
  ``execveat`` (unless execution is allowed), ``ptrace``, ``process_vm_readv/writev``, and
  ``socket`` of any family but AF_UNIX, or of AF_INET/AF_INET6 with a type other than a
  stream or datagram (raw sockets, packet sockets, netlink);
- **refused** (EPERM): io_uring (its own connect and open bypass this filter), mounts, module
  loading, kexec, reboot, swap, bpf, perf events, keyrings, userfaultfd, namespaces,
  file handles;
- a call of another architecture (x32 on x86_64 included) kills the process.
"""
from __future__ import annotations

import errno
import struct

from . import kernel

_LD_W_ABS, _JEQ, _JGE, _RET, _AND = 0x20, 0x15, 0x35, 0x06, 0x54
_ARCH_AT, _NR_AT, _ARGS_AT = 4, 0, 16
AF_UNIX, AF_INET, AF_INET6 = 1, 2, 10
SOCK_STREAM, SOCK_DGRAM = 1, 2

ASKED = ("connect", "bind", "sendto", "sendmsg", "sendmmsg", "ptrace", "process_vm_readv",
         "process_vm_writev")
EXEC = ("execve", "execveat")
REFUSED = ("io_uring_setup", "io_uring_enter", "io_uring_register", "mount", "umount2",
           "pivot_root", "swapon", "swapoff", "reboot", "init_module", "finit_module",
           "delete_module", "kexec_load", "kexec_file_load", "bpf", "perf_event_open",
           "unshare", "setns", "keyctl", "add_key", "request_key", "userfaultfd",
           "open_by_handle_at", "name_to_handle_at")


def program(allow_exec: bool) -> bytes:
    """The filter: sock_filter records (code u16, jt u8, jf u8, k u32) ready to install."""
    asked = ASKED + (() if allow_exec else EXEC)
    code = [(_LD_W_ABS, 0, 0, _ARCH_AT), (_JEQ, 0, "kill", kernel.audit_arch()),
            (_LD_W_ABS, 0, 0, _NR_AT)]
    if kernel.MACHINE == "x86_64":                      # the x32 ABI's numbers
        code.append((_JGE, "kill", 0, 0x40000000))
    code += [(_JEQ, "ask", 0, kernel.NR[name]) for name in asked]
    code += [(_JEQ, "refuse", 0, kernel.NR[name]) for name in REFUSED]
    code += [(_JEQ, 0, "allow", kernel.NR["socket"]),
             (_LD_W_ABS, 0, 0, _ARGS_AT),                   # socket: the family
             (_JEQ, "allow", 0, AF_UNIX), (_JEQ, "type", 0, AF_INET),
             (_JEQ, "type", "ask", AF_INET6),
             "type", (_LD_W_ABS, 0, 0, _ARGS_AT + 8),       # the type, flags masked off
             (_AND, 0, 0, 0xF), (_JEQ, "allow", 0, SOCK_STREAM),
             (_JEQ, "allow", "ask", SOCK_DGRAM),
             "allow", (_RET, 0, 0, kernel.RET_ALLOW),
             "ask", (_RET, 0, 0, kernel.RET_USER_NOTIF),
             "refuse", (_RET, 0, 0, kernel.RET_ERRNO | errno.EPERM),
             "kill", (_RET, 0, 0, kernel.RET_KILL_PROCESS)]
    return _assemble(code)


def _assemble(code) -> bytes:
    """Records with label names as jump targets → bytes (a jump is relative, 0–255)."""
    labels, at = {}, 0
    for item in code:
        if isinstance(item, str):
            labels[item] = at
        else:
            at += 1
    out, at = [], 0
    for item in code:
        if isinstance(item, str):
            continue
        op, jt, jf, k = item
        jt, jf = (labels[j] - at - 1 if isinstance(j, str) else j for j in (jt, jf))
        if not (0 <= jt <= 255 and 0 <= jf <= 255):
            raise ValueError("seccomp filter: a jump beyond 255 instructions")
        out.append(struct.pack("HBBI", op, jt, jf, k))
        at += 1
    return b"".join(out)
