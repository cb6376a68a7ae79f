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


KV_MAP = ("theta_rad=phi*0.017453292519943295,theta_dot_radps=phidot*0.017453292519943295,"
          "torque_nm=Mz*-1")
