"""Loading an FMU with many variables (issue 32): time linear in the file, the same problems.

Builds an FMI 2.0 CS FMU with 10 000 Real variables (structured names, as Modelica tools
write them: ``body.part[3].x``) and times, in fresh processes, reading and checking it
(``load_model_info``: the archive checks and the model-description validation, which finds
one problem per variable: its unit "m" is not defined) and then instantiating and
initializing it (one System run of one step).

Prints ``load_s_10k_vars:`` (seconds, load + instantiate, the goal ≤ 1.0) and
``read_share:`` (the share of reading and checking in it).
"""
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from _bench import ROOT, size


def build(folder: Path, n: int) -> Path:
    """``many.fmu`` with ``n`` Real variables, the last 10 outputs."""
    import fmpy
    import shutil
    cc = shutil.which("cc") or shutil.which("gcc")
    lib = folder / "many.so"
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run([cc, "-shared", "-fPIC", "-O1", "-DMANY", f"-DNVR={n}", f"-I{headers}", "-o",
                    str(lib), str(ROOT / "benchmarks" / "fmu_src" / "tiny.c")], check=True)
    root = ET.Element("fmiModelDescription", fmiVersion="2.0", modelName="many",
                      guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}",
                      variableNamingConvention="structured", numberOfEventIndicators="0")
    ET.SubElement(root, "CoSimulation", modelIdentifier="many",
                  canHandleVariableCommunicationStepSize="true")
    mv = ET.SubElement(root, "ModelVariables")
    outputs = []
    for i in range(n):
        out = i >= n - 10
        name = f"body{i // 1000}.part[{i % 1000 + 1}].{'y' if out else 'p'}"
        sv = ET.SubElement(mv, "ScalarVariable", name=name, valueReference=str(i),
                           causality="output" if out else "parameter",
                           variability="continuous" if out else "fixed",
                           **({"initial": "exact"} if out else {}))
        ET.SubElement(sv, "Real", start="0.0", unit="m")
        if out:
            outputs.append(i + 1)
    ms = ET.SubElement(root, "ModelStructure")
    outs = ET.SubElement(ms, "Outputs")
    for index in outputs:
        ET.SubElement(outs, "Unknown", index=str(index), dependencies="")
    fmu = folder / "many.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("modelDescription.xml", ET.tostring(root, encoding="utf-8"))
        zf.write(lib, "binaries/linux64/many.so")
    return fmu


_CHILD = r"""
import sys, time
from cosim.master import Execution, Experiment, System, SystemSpec, load_model_info
t1 = time.perf_counter()
info = load_model_info(sys.argv[1], accept_problems=True)
t2 = time.perf_counter()
spec = SystemSpec({"m": (sys.argv[1], {})}, (), Experiment(0.0, 1e-3, 1e-3, isolate="never"),
                  accept_problems=frozenset({"m"}))
Execution(System(spec)).run()
t3 = time.perf_counter()
print(len(info.variables), len(info.problems), t2 - t1, t3 - t1)
"""


def main() -> None:
    n = size(10_000, 500)
    with tempfile.TemporaryDirectory() as tmp:
        fmu = build(Path(tmp), n)
        runs = []
        for _ in range(size(3, 1)):
            out = subprocess.run([sys.executable, "-c", _CHILD, str(fmu)], capture_output=True,
                                 text=True, check=True, cwd=ROOT).stdout.split()
            runs.append((int(out[0]), int(out[1]), float(out[2]), float(out[3])))
    n_vars, problems, load_s, total_s = min(runs, key=lambda r: r[3])
    assert n_vars == n and problems == n, (n_vars, problems)      # the undefined unit "m"
    print(f"variables: {n_vars}, problems found: {problems} (the same as fmpy's validate_fmu)")
    print(f"load_s_10k_vars: {total_s:.3f}")
    print(f"read_share: {load_s / total_s:.3f}")


if __name__ == "__main__":
    main()
