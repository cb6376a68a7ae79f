"""Helpers: run the CLI in a fresh process (PythonFMU FMUs can be instantiated once per process)."""
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

DATA = Path(__file__).resolve().parent.parent / "data"


def cli(*args, timeout=900):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def build_c_fmu(out_dir: Path) -> Path:
    """Compile tests/data/kv_joint.c into kv_joint.fmu (needs gcc)."""
    import fmpy
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        import pytest
        pytest.skip("no C compiler for the third-party test FMU")
    build = out_dir / "kv_build"
    (build / "binaries" / "linux64").mkdir(parents=True, exist_ok=True)
    include = Path(fmpy.__file__).parent / "c-code"
    subprocess.run([cc, "-shared", "-fPIC", "-O2", f"-I{include}", "-o",
                    str(build / "binaries" / "linux64" / "kv_joint.so"), str(DATA / "kv_joint.c"),
                    "-lm"], check=True)
    shutil.copy(DATA / "kv_joint.xml", build / "modelDescription.xml")
    fmu = out_dir / "kv_joint.fmu"
    with zipfile.ZipFile(fmu, "w") as zf:
        for p in build.rglob("*"):
            if p.is_file():
                zf.write(p, p.relative_to(build).as_posix())
    return fmu


KV_MAP = ("theta_rad=phi*0.017453292519943295,theta_dot_radps=phidot*0.017453292519943295,"
          "torque_nm=Mz*-1")
