"""The kernel's confinement calls, through ``syscall(2)``: Landlock, seccomp, capabilities.

Linux on x86_64 or aarch64 only; every call an unprivileged process may make after
``prctl(PR_SET_NO_NEW_PRIVS)``. Nothing of ours is imported here. The constants are the
kernel's UAPI (``linux/landlock.h``, ``linux/seccomp.h``, ``linux/filter.h``); the system's
headers may be older than the running kernel, so they are written out.
"""
from __future__ import annotations

import ctypes
import os
import platform
import struct

# ------------------------------------------------------------------ syscall numbers
_NR = {
    "x86_64": {"socket": 41, "connect": 42, "sendto": 44, "sendmsg": 46, "bind": 49,
               "execve": 59, "ptrace": 101, "capset": 126, "sendmmsg": 307,
               "process_vm_readv": 310, "process_vm_writev": 311, "seccomp": 317,
               "execveat": 322, "io_uring_setup": 425, "io_uring_enter": 426,
               "io_uring_register": 427, "pidfd_getfd": 438, "landlock_create_ruleset": 444,
               "landlock_add_rule": 445, "landlock_restrict_self": 446, "mount": 165,
               "umount2": 166, "pivot_root": 155, "swapon": 167, "swapoff": 168,
               "reboot": 169, "init_module": 175, "finit_module": 313,
               "delete_module": 176, "kexec_load": 246, "kexec_file_load": 320, "bpf": 321,
               "perf_event_open": 298, "unshare": 272, "setns": 308, "keyctl": 250,
               "add_key": 248, "request_key": 249, "userfaultfd": 323,
               "open_by_handle_at": 304, "name_to_handle_at": 303},
    "aarch64": {"socket": 198, "connect": 203, "sendto": 206, "sendmsg": 211, "bind": 200,
                "execve": 221, "ptrace": 117, "capset": 91, "sendmmsg": 269,
                "process_vm_readv": 270, "process_vm_writev": 271, "seccomp": 277,
                "execveat": 281, "io_uring_setup": 425, "io_uring_enter": 426,
                "io_uring_register": 427, "pidfd_getfd": 438,
                "landlock_create_ruleset": 444, "landlock_add_rule": 445,
                "landlock_restrict_self": 446, "mount": 40, "umount2": 39, "pivot_root": 41,
                "swapon": 224, "swapoff": 225, "reboot": 142, "init_module": 105,
                "finit_module": 273, "delete_module": 106, "kexec_load": 104,
                "kexec_file_load": 294, "bpf": 280, "perf_event_open": 241, "unshare": 97,
                "setns": 268, "keyctl": 219, "add_key": 217, "request_key": 218,
                "userfaultfd": 282, "open_by_handle_at": 265, "name_to_handle_at": 264},
}
_AUDIT_ARCH = {"x86_64": 0xC000003E, "aarch64": 0xC00000B7}
MACHINE = platform.machine()
NR = _NR.get(MACHINE, {})

# ------------------------------------------------------------------ Landlock (ABI 1-6)
FS_EXECUTE, FS_WRITE_FILE, FS_READ_FILE, FS_READ_DIR = 1 << 0, 1 << 1, 1 << 2, 1 << 3
FS_REMOVE_DIR, FS_REMOVE_FILE, FS_MAKE_CHAR, FS_MAKE_DIR = 1 << 4, 1 << 5, 1 << 6, 1 << 7
FS_MAKE_REG, FS_MAKE_SOCK, FS_MAKE_FIFO, FS_MAKE_BLOCK = 1 << 8, 1 << 9, 1 << 10, 1 << 11
FS_MAKE_SYM, FS_REFER, FS_TRUNCATE, FS_IOCTL_DEV = 1 << 12, 1 << 13, 1 << 14, 1 << 15
FS_ALL = (1 << 16) - 1                                  # every right up to ABI 5
#: the rights a rule on a file (not a folder) may carry
FS_FILE_RIGHTS = FS_EXECUTE | FS_WRITE_FILE | FS_READ_FILE | FS_TRUNCATE | FS_IOCTL_DEV
FS_READ = FS_READ_FILE | FS_READ_DIR
FS_WRITE = FS_ALL & ~(FS_EXECUTE | FS_MAKE_CHAR | FS_MAKE_BLOCK | FS_IOCTL_DEV)
NET_BIND_TCP, NET_CONNECT_TCP = 1 << 0, 1 << 1
SCOPE_ABSTRACT_UNIX_SOCKET, SCOPE_SIGNAL = 1 << 0, 1 << 1
#: ABI 4 brought TCP rules, ABI 6 the scopes (signals, abstract UNIX sockets): both needed
MIN_LANDLOCK_ABI = 6
_RULE_PATH_BENEATH, _RULE_NET_PORT = 1, 2

# ------------------------------------------------------------------ seccomp
_SET_MODE_FILTER, _GET_NOTIF_SIZES = 1, 3
_FLAG_NEW_LISTENER = 1 << 3
RET_ALLOW, RET_USER_NOTIF, RET_ERRNO = 0x7FFF0000, 0x7FC00000, 0x00050000
RET_KILL_PROCESS = 0x80000000
NOTIF_RECV, NOTIF_SEND, NOTIF_ID_VALID = 0xC0502100, 0xC0182101, 0x40082102
NOTIF_BYTES, RESP_BYTES = 80, 24
FLAG_CONTINUE = 1
_PR_SET_NO_NEW_PRIVS, _PR_CAPBSET_DROP = 38, 24

_LIBC = ctypes.CDLL(None, use_errno=True)
_LIBC.syscall.restype = ctypes.c_long
_LIBC.ioctl.argtypes = (ctypes.c_int, ctypes.c_ulong, ctypes.c_void_p)


def _call(name: str, *args) -> int:
    """``syscall(NR[name], *args)``; OSError with the kernel's errno on failure."""
    result = _LIBC.syscall(ctypes.c_long(NR[name]), *args)
    if result < 0:
        err = ctypes.get_errno()
        raise OSError(err, f"{name}: {os.strerror(err)}")
    return result


def landlock_abi() -> int:
    """The running kernel's Landlock ABI version (0: none, or not enabled at boot)."""
    if "landlock_create_ruleset" not in NR:
        return 0
    try:
        return _call("landlock_create_ruleset", None, ctypes.c_size_t(0), ctypes.c_uint32(1))
    except OSError:
        return 0


def seccomp_notify_available() -> bool:
    """True if seccomp user notification is there (Linux 5.0 and later, seccomp built in)."""
    if MACHINE not in _AUDIT_ARCH:
        return False
    sizes = (ctypes.c_uint16 * 3)()
    try:
        _call("seccomp", ctypes.c_uint(_GET_NOTIF_SIZES), ctypes.c_uint(0), sizes)
    except OSError:
        return False
    return sizes[0] <= NOTIF_BYTES and sizes[1] <= RESP_BYTES


def no_new_privs() -> None:
    if _LIBC.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_NO_NEW_PRIVS)")


def drop_capabilities() -> None:
    """No capabilities left in this process (root's as well): bounding set, then
    effective, permitted and inheritable sets emptied (``capset`` of version 3)."""
    for cap in range(64):
        if _LIBC.prctl(_PR_CAPBSET_DROP, cap, 0, 0, 0) != 0 and ctypes.get_errno() != 22:
            raise OSError(ctypes.get_errno(), f"prctl(PR_CAPBSET_DROP, {cap})")
    header = struct.pack("Ii", 0x20080522, 0)
    data = ctypes.create_string_buffer(24)                # two zeroed cap_user_data_t
    _call("capset", ctypes.c_char_p(header), data)


def landlock_restrict(paths: dict, connect_ports, abi: int) -> None:
    """Confine this thread (and what it starts later) to ``paths`` ({path: rights}) and TCP
    connections to ``connect_ports``; no TCP bind; signals and abstract UNIX sockets only
    within the confined processes. A path that is a file gets its file rights only."""
    handled_fs = FS_ALL if abi >= 5 else FS_ALL & ~FS_IOCTL_DEV
    attr = struct.pack("QQQ", handled_fs, NET_BIND_TCP | NET_CONNECT_TCP,
                       SCOPE_ABSTRACT_UNIX_SOCKET | SCOPE_SIGNAL)
    ruleset = _call("landlock_create_ruleset", ctypes.c_char_p(attr),
                    ctypes.c_size_t(len(attr)), ctypes.c_uint32(0))
    try:
        for path, rights in paths.items():
            _add_path_rule(ruleset, path, rights & handled_fs)
        for port in sorted(set(connect_ports)):
            rule = struct.pack("QQ", NET_CONNECT_TCP, port)
            _call("landlock_add_rule", ctypes.c_int(ruleset), ctypes.c_int(_RULE_NET_PORT),
                  ctypes.c_char_p(rule), ctypes.c_uint32(0))
        _call("landlock_restrict_self", ctypes.c_int(ruleset), ctypes.c_uint32(0))
    finally:
        os.close(ruleset)


def _add_path_rule(ruleset: int, path: str, rights: int) -> None:
    try:
        fd = os.open(path, os.O_PATH | os.O_CLOEXEC)
    except OSError:
        return                                # a path that is not there grants nothing
    try:
        if not os.path.isdir(path):
            rights &= FS_FILE_RIGHTS
        rule = struct.pack("=Qi", rights, fd)           # struct landlock_path_beneath_attr
        _call("landlock_add_rule", ctypes.c_int(ruleset), ctypes.c_int(_RULE_PATH_BENEATH),
              ctypes.c_char_p(rule), ctypes.c_uint32(0))
    finally:
        os.close(fd)


def install_filter(program: bytes) -> int:
    """Install the classic-BPF ``program`` (sock_filter records) as this thread's seccomp
    filter with a user-notification listener; the listener's file descriptor."""
    prog = ctypes.create_string_buffer(program)
    fprog = struct.pack("HxxxxxxQ", len(program) // 8, ctypes.addressof(prog))
    return _call("seccomp", ctypes.c_uint(_SET_MODE_FILTER),
                 ctypes.c_uint(_FLAG_NEW_LISTENER), ctypes.c_char_p(fprog))


def pidfd_getfd(pid: int, fd: int) -> int:
    """A copy, in this process, of file descriptor ``fd`` of process ``pid``."""
    pidfd = os.pidfd_open(pid)
    try:
        return _call("pidfd_getfd", ctypes.c_int(pidfd), ctypes.c_int(fd), ctypes.c_uint(0))
    finally:
        os.close(pidfd)


def ioctl(fd: int, request: int, buf) -> int:
    """``ioctl(fd, request, buf)`` without the GIL (a notification may take its time)."""
    result = _LIBC.ioctl(fd, request, buf)
    if result < 0:
        err = ctypes.get_errno()
        raise OSError(err, os.strerror(err))
    return result


def audit_arch() -> int:
    return _AUDIT_ARCH[MACHINE]
