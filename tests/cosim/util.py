"""Helpers: run the CLI in a fresh process (PythonFMU FMUs can be instantiated once per process)."""
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

DATA = Path(__file__).resolve().parent.parent / "data"


def cli(*args, timeout=900, env=None):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, env=env)


def cli_here(capsys, *args):
    """``buscosim`` in this process, for commands that load no FMU (a subprocess costs 1 s):
    the result with ``returncode``, ``stdout`` and ``stderr`` as :func:`cli`'s; the signal
    handlers and the unraisable hook that ``main`` installs are restored afterwards."""
    import signal
    from cosim.cli.app import main
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    hook = sys.unraisablehook
    capsys.readouterr()
    try:
        code = main([str(a) for a in args])
    finally:
        for s, h in handlers.items():
            signal.signal(s, h)
        sys.unraisablehook = hook
    out = capsys.readouterr()
    return subprocess.CompletedProcess(["buscosim", *map(str, args)], code, out.out, out.err)


def tagged_env(tag: str) -> dict:
    """This process's environment plus a tag that every process a test starts inherits, so
    that the test finds its own leftovers (never other jobs' processes of the same name).
    Give the test's full ``str(tmp_path)``: folder names alone repeat across xdist workers."""
    return {**os.environ, "BUSCOSIM_TEST_TAG": tag}


def tagged_processes(tag: str, name: str = "") -> list[int]:
    """Live processes (not zombies) that carry ``tag`` in their environment and ``name`` in
    their command line."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            environ = (proc / "environ").read_bytes()
            cmdline = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode("utf-8", "replace")
            state = (proc / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:                      # gone meanwhile, or not ours to read
            continue
        if f"BUSCOSIM_TEST_TAG={tag}".encode() in environ.split(b"\0") and name in cmdline \
                and state != "Z":
            found.append(int(proc.name))
    return found


def build_c_fmu(out_dir: Path, name: str = "kv_joint") -> Path:
    """Compile tests/data/<name>.c with its <name>.xml into <name>.fmu (needs a C compiler)."""
    import fmpy
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        import pytest
        pytest.skip("no C compiler for the test FMU")
    build = out_dir / f"{name}_build"
    (build / "binaries" / "linux64").mkdir(parents=True, exist_ok=True)
    include = Path(fmpy.__file__).parent / "c-code"
    subprocess.run([cc, "-shared", "-fPIC", "-O2", f"-I{include}", f"-I{DATA}", "-o",
                    str(build / "binaries" / "linux64" / f"{name}.so"), str(DATA / f"{name}.c"),
                    "-lm"], check=True)
    shutil.copy(DATA / f"{name}.xml", build / "modelDescription.xml")
    fmu = out_dir / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as zf:
        for p in build.rglob("*"):
            if p.is_file():
                zf.write(p, p.relative_to(build).as_posix())
    return fmu


#: a system file's connections of the bus (vehicle <-> joint with standard names)
BUS_CONNECTIONS = ('connections = ["vehicle.theta_rad -> joint.theta_rad",\n'
                   '               "vehicle.theta_dot_radps -> joint.theta_dot_radps",\n'
                   '               "joint.torque_nm -> vehicle.joint_torque_nm"]\n')


def bus_system_toml(vehicle, joint, stop_s: float, gust_at_s: float, gust_n: float,
                    head: str = "") -> str:
    """A system file of the bus (vehicle <-> joint by standard names, 1 ms) with one gust
    of 0.2 s; ``head``: lines before the connections (e.g. ``record = [...]``)."""
    return head + BUS_CONNECTIONS + f"""[experiment]
stop_s = {stop_s!r}
step_s = 1e-3
[components.vehicle]
fmu = "{vehicle}"
[components.joint]
fmu = "{joint}"
[[events]]
type = "gust"
start_s = {gust_at_s!r}
duration_s = 0.2
force_n = {gust_n!r}
"""


KV_MAP = ("theta_rad=phi*0.017453292519943295,theta_dot_radps=phidot*0.017453292519943295,"
          "torque_nm=Mz*-1")


def rewrite_fmu(src, dst, change):
    """A copy of the FMU ``src`` as ``dst`` with each entry's bytes passed through
    ``change(name, data)``; an entry for which it returns None is left out."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            new = change(info.filename, zin.read(info.filename))
            if new is not None:
                zout.writestr(info.filename, new)
    return dst


#: a product timeout that only a hang reaches (a guard, never what a test measures)
HANG_ONLY_S = 600


def timeout_for(baseline_s: float, floor_s: int = 2) -> int:
    """A product timeout (``--step-timeout``, ``--point-timeout``) for a test, in whole
    seconds: twice the wall time of the healthy baseline measured in the same test (which
    bounds any one call or point of it), at least ``floor_s``. A busy machine slows the
    baseline too, so a healthy call never reaches it; only a hang does."""
    return max(floor_s, math.ceil(2.0 * baseline_s))


def deadline_s(baseline_s: float, waited_s: float = 0.0, factor: float = 3.0) -> float:
    """A deadline relative to a baseline measured in the same test, not absolute seconds
    (a busy machine slows both alike): what the product waits on purpose (``waited_s``: a
    step timeout, a grace) plus ``factor`` times the baseline (the same process's start-up
    to its readiness, or a healthy run of the same command), at least 1 s."""
    return waited_s + max(1.0, factor * baseline_s)
