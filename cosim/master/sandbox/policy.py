"""What a confined run may do: the settings a user gives and the policy a run resolves.

:class:`SandboxSettings` is what ``--sandbox`` and ``--sandbox-allow-*`` say (and the
``[sandbox]`` table of a system file, and the Python API's ``sandbox`` arguments).
:func:`resolve` turns them, for one run, into a :class:`Policy`: the folders it may read
(the FMUs' extracted folders, the run's input files, the Python installation, the system's
libraries and data) and write (the run's output folders and a private scratch folder that
the FMUs get as ``TMPDIR``), the addresses it may connect to, and whether it may start
programs. Nothing of ours is imported but the errors.
"""
from __future__ import annotations

import dataclasses
import ipaddress
import os
import site
import socket
import sys
import tempfile
from dataclasses import dataclass, field

from cosim.master.errors import ConfigError

MODES = ("auto", "on", "off")
#: what every confined run may read besides its own files: libraries, data, configuration
#: that programs and their shared libraries read at load time (never /home, /root, /proc)
SYSTEM_READ = ("/usr", "/lib", "/lib32", "/lib64", "/bin", "/sbin", "/etc/ld.so.cache",
               "/etc/ld.so.conf", "/etc/ld.so.conf.d", "/etc/localtime", "/etc/hosts",
               "/etc/nsswitch.conf", "/etc/resolv.conf", "/etc/gai.conf", "/etc/host.conf",
               "/etc/services", "/etc/protocols", "/etc/passwd", "/etc/group", "/etc/ssl",
               "/etc/ca-certificates", "/etc/alternatives", "/etc/mime.types",
               "/sys/devices/system/cpu", "/proc/self", "/proc/cpuinfo", "/proc/meminfo")
#: devices every process may read and write
DEVICES = ("/dev/null", "/dev/zero", "/dev/full", "/dev/random", "/dev/urandom")


@dataclass(frozen=True)
class SandboxSettings:
    """The user's choice: ``mode`` auto (confine a run that holds an FMU we did not build),
    on (every run), off (none); what is granted beyond the policy by name."""

    mode: str = "auto"
    allow_read: tuple = ()             # paths, also folders (read beneath)
    allow_write: tuple = ()
    allow_connect: tuple = ()          # "HOST:PORT" texts ("[::1]:27000" for IPv6)
    allow_exec: bool = False
    #: the confined process's address space [MiB] (RLIMIT_AS; None: no limit)
    memory_mb: float | None = None

    def problems(self, where: str = "--sandbox") -> list[str]:
        """Every problem of these settings, each naming its option."""
        out = []
        if self.mode not in MODES:
            out.append(f"{where} {self.mode!r}: use auto, on or off")
        if self.memory_mb is not None and not (isinstance(self.memory_mb, (int, float))
                                               and self.memory_mb >= 64):
            out.append(f"{where}-memory-mb {self.memory_mb!r}: give a size in MiB >= 64 "
                       "(the master's own Python in the confined process needs ~200)")
        for text in self.allow_connect:
            try:
                parse_endpoint(text)
            except ValueError as exc:
                out.append(f"{where}-allow-connect {text!r}: {exc}")
        return out


def parse_endpoint(text: str) -> tuple[str, int]:
    """``"HOST:PORT"`` (or ``"[IPv6]:PORT"``) → (host, port); ValueError saying the form."""
    host, sep, port = str(text).strip().rpartition(":")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError("give HOST:PORT with a port 1-65535, e.g. 10.1.2.3:27000 or "
                         "[::1]:27000")
    return host, int(port)


@dataclass(frozen=True)
class Endpoint:
    """An address a confined run may connect to (TCP) or send to (UDP): ``text`` as given."""

    text: str
    addresses: frozenset               # the host's IP addresses (a name resolved once)
    port: int


@dataclass(frozen=True)
class Policy:
    """One confined run's rules (:func:`resolve`)."""

    settings: SandboxSettings
    read: tuple
    write: tuple
    connect: tuple                     # Endpoint
    scratch: str                       # the FMUs' TMPDIR, writable, removed after the run
    devices: tuple = DEVICES
    extra: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return {"settings": dataclasses.asdict(self.settings), "read": list(self.read),
                "write": list(self.write), "scratch": self.scratch,
                "connect": [[e.text, sorted(e.addresses), e.port] for e in self.connect]}

    @classmethod
    def from_json(cls, data: dict) -> "Policy":
        settings = SandboxSettings(**{k: tuple(v) if isinstance(v, list) else v
                                      for k, v in data["settings"].items()})
        return cls(settings, tuple(data["read"]), tuple(data["write"]),
                   tuple(Endpoint(t, frozenset(a), p) for t, a, p in data["connect"]),
                   data["scratch"])

    def allows(self, address: str, port: int) -> bool:
        return any(port == e.port and address in e.addresses for e in self.connect)

    def record(self) -> dict:
        """The sidecar's account of the confinement."""
        return {"confined": True, "mode": self.settings.mode, "read": list(self.read),
                "write": list(self.write), "scratch_tmpdir": self.scratch,
                "connect": [e.text for e in self.connect],
                "exec": self.settings.allow_exec, "memory_mb": self.settings.memory_mb}


def resolve(settings: SandboxSettings, inputs, outputs) -> Policy:
    """The policy of one run: ``inputs`` (files and folders it reads: FMUs, their extracted
    folders, system and map files), ``outputs`` (files or folders it writes: a file's folder
    is granted, made if missing). A private scratch folder is made for it."""
    problems = settings.problems()
    connect = []
    for text in settings.allow_connect:
        try:
            connect.append(_endpoint(text))
        except ValueError as exc:
            problems.append(f"--sandbox-allow-connect {text!r}: {exc}")
    if problems:
        raise ConfigError("; ".join(dict.fromkeys(problems)))
    write = [_folder_of(p) for p in outputs] + [os.path.abspath(p) for p in settings.allow_write]
    read = [os.path.abspath(str(p)) for p in (*inputs, *settings.allow_read)]
    # named like an extraction folder of this process: removed by the next process if this
    # one is killed before it removes it (cosim.master's stale-extraction rule)
    scratch = tempfile.mkdtemp(prefix=f"buscosim_fmu_{os.getpid()}_sandbox_")
    return Policy(settings, _compact(read + python_paths() + list(SYSTEM_READ)),
                  _compact(write), tuple(connect), scratch)


def _compact(paths) -> tuple:
    """``paths`` without those beneath another of them (the rule of a folder covers them)."""
    unique = sorted(set(paths))
    kept = [p for p in unique if not any(p != q and p.startswith(q.rstrip("/") + "/")
                                         for q in unique)]
    return tuple(p for p in dict.fromkeys(paths) if p in kept)


def python_paths() -> list[str]:
    """The Python installation this process runs on: prefixes, sys.path, site-packages."""
    paths = {sys.prefix, sys.base_prefix, sys.exec_prefix, sys.base_exec_prefix,
             os.path.dirname(os.path.realpath(sys.executable))}
    paths.update(p for p in sys.path if p and os.path.exists(p))
    try:
        paths.update(site.getsitepackages() + [site.getusersitepackages()])
    except AttributeError:                    # a virtualenv's old site module
        pass
    known = sorted(os.path.abspath(p) for p in paths if os.path.exists(p))
    return known + sorted(_hooked_roots(known))


def _hooked_roots(known) -> set:
    """The folders holding top-level packages loaded here from outside ``known`` (an editable
    install's packages are found by an import hook, not on sys.path): the whole folder, so
    that the packages not yet imported load as well."""
    roots = set()
    for name, module in list(sys.modules.items()):
        path = vars(module).get("__file__") if hasattr(module, "__dict__") else None
        if not path or "." in name or not os.path.basename(path).startswith("__init__."):
            continue
        root = os.path.dirname(os.path.dirname(os.path.abspath(path)))
        if not any(root == k or root.startswith(k.rstrip("/") + "/") for k in known):
            roots.add(root)
    return roots


def _folder_of(path) -> str:
    path = os.path.abspath(str(path))
    folder = path if os.path.isdir(path) else os.path.dirname(path)
    os.makedirs(folder, exist_ok=True)
    return folder


def _endpoint(text: str) -> Endpoint:
    host, port = parse_endpoint(text)
    try:
        addresses = frozenset([str(ipaddress.ip_address(host))])
    except ValueError:
        try:
            infos = socket.getaddrinfo(host, port, proto=socket.IPPROTO_TCP)
        except OSError as exc:
            raise ValueError(f"the host {host!r} is not known here ({exc.strerror}); give "
                             "its address") from None
        addresses = frozenset(str(ipaddress.ip_address(i[4][0])) for i in infos)
    return Endpoint(str(text).strip(), addresses, port)
