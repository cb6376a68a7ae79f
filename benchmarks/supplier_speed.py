"""A supplier's joint FMU against ours (issue 31): the same C model, packaged as a third party's.

The default bus, 60 s at 1 ms, with the joint as (a) our ``joint_A.fmu`` and (b) the same
file re-packaged as a supplier's (``generationTool`` "SupplierTool 4.2": ``--isolate auto``
treats it as third-party), each as a whole ``buscosim run`` command in a fresh process,
alternating rounds, the fastest counts (a shared, noisy machine); (c) our FMI 3.0 build of the
same model, CPU per step of the step loop in this process against (a)'s; (d) the same
circuit built as a Model-Exchange-only FMU (``build_joint(..., interface="model-exchange")``,
integrated by CVODE between the communication points), CPU per step against (a)'s. Prints
``supplier_over_ours:`` (command wall time, (b)/(a); goal <= 1.2), ``fmi3_over_fmi2:`` (CPU
per step; goal <= 1.2), ``me_over_cs:`` (CPU per step, (d)/(a); goal <= 3) and
``compare_supplier_over_ours:`` (``buscosim compare`` of 3 FMUs x 2 loads x 4 speeds, the
supplier-packaged copies against ours; goal <= 1.3).
"""
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from _bench import size

STOP_S, ROUNDS = size(60.0, 1.0), size(3, 1)
SPEEDS, LOADS = size("30,40,50,60", "40"), size("empty,full", "empty")


def supplier_copy(src: Path, dst: Path) -> Path:
    """``src`` with another tool's name in its model description (the bytes otherwise ours)."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == "modelDescription.xml":
                text = data.decode()
                start = text.index('generationTool="') + len('generationTool="')
                data = (text[:start] + "SupplierTool 4.2" + text[text.index('"', start):]).encode()
            zout.writestr(info, data)
    return dst


def _command_s(cli, args) -> float:
    t = time.perf_counter()
    subprocess.run(cli + args, check=True, capture_output=True)
    return time.perf_counter() - t


def _loop_us(joint: Path, vehicle: Path, spent: list) -> tuple[float, str]:
    """CPU µs per step of the step loop (start-up excluded: core_vs_c_loop's timing), in
    this process with ``--isolate never``; and the loop that ran."""
    from cosim.bus.run import BUS_EVENTS
    from cosim.bus.system import RunOptions, default_system
    from cosim.master import Execution, System
    spec, _ = default_system(RunOptions(joint_fmu=str(joint), vehicle_fmu=str(vehicle),
                                        stop_s=STOP_S, isolate="never"))
    ex = Execution(System(spec), event_kinds=BUS_EVENTS)
    spent.clear()
    result = ex.run()
    assert result.status == "ok", result.reason
    return sum(spent) / ex.n * 1e6, result.engine


def main():
    from cosim.bus.build import build_all, build_joint
    from core_vs_c_loop import _timed_loops
    spent = _timed_loops()
    cli = [sys.executable, "-m", "cosim.cli"]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        build_all(tmp / "fmus")
        ours = {n: tmp / "fmus" / f"joint_{n}.fmu" for n in ("A", "B", "linear")}
        theirs = {n: supplier_copy(p, tmp / f"supplier_{n}.fmu") for n, p in ours.items()}
        fmi3 = build_joint("A", tmp / "fmi3", fmi_version="3")
        me = build_joint("A", tmp / "me", interface="model-exchange")
        vehicle = tmp / "fmus" / "vehicle.fmu"
        run = ["run", "--quiet", "--vehicle", str(vehicle), "--stop-time", str(STOP_S)]
        best = {"ours": float("inf"), "supplier": float("inf"), "cmp_ours": float("inf"),
                "cmp_supplier": float("inf"), "fmi2": float("inf"), "fmi3": float("inf"),
                "me": float("inf")}
        for _ in range(ROUNDS):
            for key, joint in (("ours", ours["A"]), ("supplier", theirs["A"])):
                best[key] = min(best[key], _command_s(cli, run + [
                    "--joint", str(joint), "--out", str(tmp / f"{key}.csv")]))
            for key, joints in (("cmp_ours", ours), ("cmp_supplier", theirs)):
                best[key] = min(best[key], _command_s(cli, [
                    "compare", *map(str, joints.values()), "--vehicle", str(vehicle),
                    "--loads", LOADS, "--speeds-kmh", SPEEDS, "--quiet", "--fresh",
                    "--out", str(tmp / key)]))
            for key, joint in (("fmi2", ours["A"]), ("fmi3", fmi3), ("me", me)):
                us, engine = _loop_us(joint, vehicle, spent)
                best[key] = min(best[key], us)
                engines = best.setdefault("engines", {})
                engines[key] = engine
    print(f"buscosim run, {STOP_S:g} s: ours {best['ours']:.2f} s, the supplier copy "
          f"{best['supplier']:.2f} s (fastest of {ROUNDS})")
    print(f"step loop: FMI 2.0 {best['fmi2']:.2f} us/step ({best['engines']['fmi2']}), "
          f"FMI 3.0 {best['fmi3']:.2f} us/step ({best['engines']['fmi3']}), "
          f"Model Exchange {best['me']:.2f} us/step ({best['engines']['me']})")
    print(f"compare: ours {best['cmp_ours']:.2f} s, the supplier copies "
          f"{best['cmp_supplier']:.2f} s")
    print(f"supplier_over_ours: {best['supplier'] / best['ours']:.2f}")
    print(f"fmi3_over_fmi2: {best['fmi3'] / best['fmi2']:.2f}")
    print(f"me_over_cs: {best['me'] / best['fmi2']:.2f}")
    print(f"compare_supplier_over_ours: {best['cmp_supplier'] / best['cmp_ours']:.2f}")


if __name__ == "__main__":
    main()
