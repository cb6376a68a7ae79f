"""The parent's side of a confined process: it answers the filter's questions and names
each refusal.

A thread reads the seccomp listener of the child (:mod:`.confine` hands it over). For each
call the filter asks about, it reads the call's arguments from the child's memory
(``/proc/<pid>/mem``), decides by the policy, records a refusal — in the shared refusal
buffer, *before* the answer, so that the child's notices have it when the call returns — and
answers: the call goes on (allowed) or fails with EACCES/EPERM (refused).

A multi-threaded FMU could change an address between our reading and the kernel's: an
allowed connect may then reach another host on an allowed TCP port (Landlock holds the
port), or, for UDP, another address. Refused calls never go on, so a refusal cannot be
raced.
"""
from __future__ import annotations

import errno
import ipaddress
import json
import os
import select
import struct
import threading

from . import bpf, kernel

REFUSALS_BYTES = 1 << 16
_FAMILIES = {1: "AF_UNIX", 2: "AF_INET", 10: "AF_INET6", 16: "AF_NETLINK", 17: "AF_PACKET",
             4: "AF_IPX", 5: "AF_APPLETALK", 9: "AF_X25", 29: "AF_CAN", 31: "AF_BLUETOOTH",
             38: "AF_ALG", 40: "AF_VSOCK", 44: "AF_XDP"}
_TYPES = {1: "SOCK_STREAM", 2: "SOCK_DGRAM", 3: "SOCK_RAW", 4: "SOCK_RDM",
          5: "SOCK_SEQPACKET", 10: "SOCK_PACKET"}


def write_refusals(buf, refusals: list) -> None:
    """The refusals so far into the shared buffer (a length, then JSON): the child reads them."""
    data = json.dumps(refusals).encode()[:REFUSALS_BYTES - 8]
    buf[8:8 + len(data)] = data
    buf[0:8] = struct.pack("Q", len(data))


def read_refusals(buf) -> list:
    """[{"who", "what", "option", "count"}, ...] from the shared buffer."""
    (n,) = struct.unpack("Q", buf[0:8])
    return json.loads(bytes(buf[8:8 + n])) if n else []


class Watcher:
    """Answers the filter's questions of one confined process tree until its listener is
    closed or :meth:`stop` is called. ``who()``: the FMU call in progress ("joint (x.fmu):
    fmi2DoStep(…)"), or None."""

    def __init__(self, listener: int, policy, buffer, who):
        self.listener, self.policy, self.buffer, self.who = listener, policy, buffer, who
        self.refusals: list = []
        self._stop_r, self._stop_w = os.pipe()
        self._thread = threading.Thread(target=self._loop, name="sandbox-watch", daemon=True)
        self._thread.start()

    def stop(self) -> list:
        """End the thread, close the listener; the refusals."""
        os.write(self._stop_w, b"x")
        self._thread.join()
        for fd in (self.listener, self._stop_r, self._stop_w):
            os.close(fd)
        return self.refusals

    def _loop(self) -> None:
        poller = select.poll()
        poller.register(self.listener, select.POLLIN)
        poller.register(self._stop_r, select.POLLIN)
        while True:
            for fd, event in poller.poll():
                if fd == self._stop_r or event & (select.POLLHUP | select.POLLERR):
                    return
                self._answer()

    def _answer(self) -> None:
        notif = bytearray(kernel.NOTIF_BYTES)
        try:
            kernel.ioctl(self.listener, kernel.NOTIF_RECV, _address(notif))
        except OSError:                       # the caller died meanwhile
            return
        nid, pid, _flags, nr, _arch, _ip = struct.unpack_from("QIIiIQ", notif)
        args = struct.unpack_from("6Q", notif, 32)
        try:
            refusal = self._decide(pid, nr, args)
        except OSError:                       # its memory is gone: it died
            refusal = None
        code = 0
        if refusal is not None:
            code = refusal.pop("errno")
            self._record(refusal)
        resp = bytearray(struct.pack("QqiI", nid, 0, -code if code else 0,
                                     0 if code else kernel.FLAG_CONTINUE))
        try:
            kernel.ioctl(self.listener, kernel.NOTIF_SEND, _address(resp))
        except OSError:
            pass

    def _record(self, refusal: dict) -> None:
        refusal["who"] = self.who()
        for old in self.refusals:
            if all(old[k] == refusal[k] for k in ("who", "what")):
                old["count"] += 1
                break
        else:
            self.refusals.append({**refusal, "count": 1})
        write_refusals(self.buffer, self.refusals)

    def _decide(self, pid: int, nr: int, args) -> dict | None:
        """None (the call goes on) or the refusal: what, the option lifting it, errno."""
        name = _NAMES.get(nr, str(nr))
        mem = _Memory(pid)
        try:
            if name in ("connect", "bind"):
                return self._address_call(name, mem.sockaddr(args[1], args[2]))
            if name == "sendto":
                return None if not args[4] else self._address_call(
                    "send", mem.sockaddr(args[4], args[5]))
            if name in ("sendmsg", "sendmmsg"):
                return self._messages(name, mem, args)
            if name in ("execve", "execveat"):
                program = mem.string(args[1] if name == "execveat" else args[0])
                return _refused(f"run {program}", "--sandbox-allow-exec", errno.EPERM)
            if name == "socket":
                family = _FAMILIES.get(args[0] & 0xFFFF, f"family {args[0] & 0xFFFF}")
                kind = _TYPES.get(args[1] & 0xF, f"type {args[1] & 0xF}")
                return _refused(f"open a socket ({family}, {kind})", None, errno.EACCES)
            return _refused(f"call {name} on process {args[1] if name == 'ptrace' else args[0]}",
                            None, errno.EPERM)
        finally:
            mem.close()

    def _messages(self, name: str, mem, args) -> dict | None:
        count = 1 if name == "sendmsg" else min(int(args[2]), 1024)
        for i in range(count):                 # struct msghdr (56 bytes; mmsghdr: 64)
            head = mem.read(args[1] + i * 64, 16)
            address, length = struct.unpack("QI4x", head)
            if address:
                refusal = self._address_call("send", mem.sockaddr(address, length))
                if refusal is not None:
                    return refusal
        return None

    def _address_call(self, verb: str, address) -> dict | None:
        family, host, port = address
        if family == "AF_UNIX":
            if verb == "bind":                 # a socket file: Landlock's rules decide
                return None
            return _refused(f"{'connect' if verb == 'connect' else 'send'} to the UNIX "
                            f"socket {host}", None, errno.EACCES)
        if family not in ("AF_INET", "AF_INET6"):
            return _refused(f"{verb} on a socket of {family}", None, errno.EACCES)
        endpoint = f"[{host}]:{port}" if family == "AF_INET6" else f"{host}:{port}"
        if verb == "bind":
            return _refused(f"listen on {endpoint}", None, errno.EACCES)
        if self.policy.allows(host, port):
            return None
        what = f"connect to {endpoint}" if verb == "connect" else f"send to {endpoint}"
        return _refused(what, f"--sandbox-allow-connect {endpoint}", errno.EACCES)


def _refused(what: str, option: str | None, code: int) -> dict:
    return {"what": what, "option": option, "errno": code}


def refusal_text(refusal: dict) -> str:
    """"joint (x.fmu), in fmi2ExitInitializationMode(…), tried to connect to 127.0.0.1:5:
    refused by the sandbox; allow it with --sandbox-allow-connect 127.0.0.1:5"."""
    who = refusal.get("who") or "the run's process, in no FMU call,"
    if ": " in who:
        name, call = who.split(": ", 1)
        who = f"{name}, in {call},"
    times = f" ({refusal['count']} times)" if refusal.get("count", 1) > 1 else ""
    lift = (f"allow it with {refusal['option']}" if refusal.get("option") else
            "no option allows it but --sandbox off")
    return f"{who} tried to {refusal['what']}{times}: {REFUSED}; {lift}"


#: the words that mark a notice as a refusal of the sandbox (:func:`is_refusal`)
REFUSED = "refused by the sandbox"


def is_refusal(notice: str) -> bool:
    """True if ``notice`` is one of :func:`refusal_text`'s sentences."""
    return f": {REFUSED}; " in notice


class _Memory:
    """Reads of a stopped caller's memory."""

    def __init__(self, pid: int):
        self.fd = os.open(f"/proc/{pid}/mem", os.O_RDONLY | os.O_CLOEXEC)

    def read(self, address: int, n: int) -> bytes:
        return os.pread(self.fd, n, address)

    def string(self, address: int, limit: int = 4096) -> str:
        data = self.read(address, limit) if address else b""
        return data.split(b"\0", 1)[0].decode(errors="replace") or "(no path)"

    def sockaddr(self, address: int, length: int):
        """(family name, host or path, port) of a struct sockaddr in the caller."""
        data = self.read(address, min(int(length), 128)) if address else b""
        if len(data) < 2:
            return "none", "?", 0
        family = struct.unpack_from("H", data)[0]
        name = _FAMILIES.get(family, f"family {family}")
        if family == bpf.AF_UNIX:
            path = data[2:]
            text = ("@" + path[1:].split(b"\0")[0].decode(errors="replace")
                    if path[:1] == b"\0" else path.split(b"\0")[0].decode(errors="replace"))
            return name, text, 0
        if family == bpf.AF_INET and len(data) >= 8:
            return name, str(ipaddress.IPv4Address(data[4:8])), struct.unpack(">H", data[2:4])[0]
        if family == bpf.AF_INET6 and len(data) >= 24:
            return name, str(ipaddress.IPv6Address(data[8:24])), \
                struct.unpack(">H", data[2:4])[0]
        return name, "?", 0

    def close(self) -> None:
        os.close(self.fd)


def _address(buf: bytearray) -> int:
    import ctypes
    return ctypes.addressof((ctypes.c_char * len(buf)).from_buffer(buf))


_NAMES = {nr: name for name, nr in kernel.NR.items()}
