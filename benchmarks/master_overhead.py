"""Master overhead: two tiny C FMUs (mass + spring-damper in a loop), 10 s at 1 ms.

Run side by side in one process: our master (cosim.master.execution.execution) on the compiled core and
on the Python loop, fmpy.ssp.simulate_ssp on the same system exported as SSP, and libcosim
(libcosimpy, when installed) on that SSP file, which also checks that our export runs in
another master with the same result. Prints µs/step of each, ``speedup_vs_simulate_ssp:``,
``speedup_vs_libcosim:`` (when installed), then the default bus against a plain C loop
(:mod:`core_vs_c_loop`: ``us_per_step_core:``, ``ratio_to_c_loop:``). Needs a C compiler.
"""
import dataclasses
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _bench import size  # noqa: E402

STOP_S, ROUNDS = size(10.0, 0.5), size(3, 1)
#: two stop times of the isolated runs: the difference of their steps prices a step
ISOLATED_STOPS_S = size((0.5, 2.0), (0.1, 0.3))
_MD = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{name}" guid="{{{guid}}}" generationTool="buscosim benchmark">
  <CoSimulation modelIdentifier="{name}" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
{variables}
  </ModelVariables>
  <ModelStructure><Outputs>{outs}</Outputs><InitialUnknowns>{outs}</InitialUnknowns></ModelStructure>
</fmiModelDescription>
"""
_VAR = ('    <ScalarVariable name="{n}" valueReference="{vr}" causality="{c}" variability="continuous"'
        '{init}><Real{start}/></ScalarVariable>')
MODELS = {"mass": ("MASS", [("F", "input"), ("x", "output"), ("v", "output")]),
          "spring": ("SPRING", [("x", "input"), ("v", "input"), ("F", "output")])}


def build(out: Path) -> dict:
    import fmpy
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        sys.exit("master_overhead: needs a C compiler (gcc)")
    paths = {}
    for i, (name, (macro, vars_)) in enumerate(MODELS.items()):
        root = out / name
        (root / "binaries" / "linux64").mkdir(parents=True)
        subprocess.run([cc, "-O2", "-shared", "-fPIC", f"-D{macro}",
                        f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(HERE / "fmu_src" / "tiny.c"),
                        "-o", str(root / "binaries" / "linux64" / f"{name}.so")], check=True)
        lines = [_VAR.format(n=n, vr=vr, c=c, init=' initial="calculated"' if c == "output" else "",
                             start="" if c == "output" else ' start="0"')
                 for vr, (n, c) in enumerate(vars_)]
        outs = "".join(f'<Unknown index="{j + 1}"/>' for j, (_, c) in enumerate(vars_) if c == "output")
        guid = f"00000000-0000-0000-0000-00000000000{i}"
        (root / "modelDescription.xml").write_text(_MD.format(name=name, guid=guid,
                                                              variables="\n".join(lines), outs=outs))
        fmu = out / f"{name}.fmu"
        with zipfile.ZipFile(fmu, "w") as zf:
            for p in root.rglob("*"):
                if p.is_file():
                    zf.write(p, p.relative_to(root).as_posix())
        paths[name] = fmu
    return paths


def main():
    from fmpy.ssp.simulation import simulate_ssp

    from cosim.master.execution.execution import Execution
    from cosim.master.system.ssp import export_ssp
    from cosim.master.system.spec import Connection, Experiment, System, SystemSpec
    with tempfile.TemporaryDirectory() as tmp:
        fmus = build(Path(tmp))
        spec = SystemSpec({"mass": (str(fmus["mass"]), {}), "spring": (str(fmus["spring"]), {})},
                          (Connection("mass.x", "spring.x"), Connection("mass.v", "spring.v"),
                           Connection("spring.F", "mass.F")),
                          Experiment(0.0, STOP_S, 1e-3, "jacobi", isolate="never"),
                          record=("mass.x",))
        system = System(spec)
        python = System(dataclasses.replace(spec, experiment=dataclasses.replace(
            spec.experiment, engine="python")))
        isolated = {stop: System(dataclasses.replace(spec, experiment=dataclasses.replace(
            spec.experiment, isolate="always", stop_s=stop))) for stop in ISOLATED_STOPS_S}
        ssp = export_ssp(system, Path(tmp) / "loop.ssp")
        n = int(round(STOP_S / 1e-3))
        ours = theirs = ours_py = float("inf")
        for _ in range(ROUNDS):            # interleaved repeats, best of each (shared, noisy machine)
            t = time.perf_counter()
            res = Execution(system).run()
            ours = min(ours, (time.perf_counter() - t) / n * 1e6)
            t = time.perf_counter()
            Execution(python).run()
            ours_py = min(ours_py, (time.perf_counter() - t) / n * 1e6)
            t = time.perf_counter()
            ref = simulate_ssp(str(ssp), stop_time=STOP_S, step_size=1e-3)
            theirs = min(theirs, (time.perf_counter() - t) / len(ref) * 1e6)
        print(f"our master (core):    {ours:7.2f} us/step ({res.steps_done} steps, status "
              f"{res.status}, engine {res.engine})")
        print(f"our master (Python):  {ours_py:7.2f} us/step")
        print(f"fmpy simulate_ssp:    {theirs:7.2f} us/step ({len(ref)} steps: time accumulated)")
        # the workers' start-up (two processes, ~0.3 s) is not a step's cost: the extra
        # time of 1500 more steps is
        wall, steps = {}, {}
        for _ in range(ROUNDS):            # fastest of the rounds, as above
            for stop, sys_ in isolated.items():
                t = time.perf_counter()
                steps[stop] = Execution(sys_).run().steps_done
                wall[stop] = min(wall.get(stop, float("inf")), time.perf_counter() - t)
        short, long = ISOLATED_STOPS_S
        iso_us = (wall[long] - wall[short]) / (steps[long] - steps[short]) * 1e6
        start_s = wall[short] - steps[short] * iso_us * 1e-6
        print(f"our master, both FMUs isolated (--isolate always): {iso_us:7.2f} us/step "
              f"({iso_us / ours_py:.1f}x the in-process Python loop: one shared-memory hand-off per "
              f"FMU and step; start-up of the two workers {start_s:.2f} s)")
        lc = libcosim_us_per_step(ssp, Path(tmp) / "ssp", n)
        x_ours = res.recorder.column("mass.x")[-1]
        if lc is None:
            print("libcosimpy:           not installed (pip install libcosimpy; skipped)")
        else:
            print(f"libcosim (our SSP):   {lc[0]:7.2f} us/step, x(10 s) = {lc[1]:.15g} "
                  f"(ours {x_ours:.15g}, rel. diff {abs(lc[1] / x_ours - 1):.1e})")
        print(f"speedup_vs_simulate_ssp: {theirs / ours:.2f}")
        if lc is not None:
            print(f"speedup_vs_libcosim: {lc[0] / ours:.2f}")
    sys.path.insert(0, str(HERE))
    import core_vs_c_loop
    core_vs_c_loop.main()


def libcosim_us_per_step(ssp: Path, unpack: Path, n: int):
    """Run our exported SSP in libcosim (times in integer ns); (µs/step, x at the end) or None."""
    try:
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
    except ImportError:
        return None
    log_output_level(CosimLogLevel.ERROR)
    with zipfile.ZipFile(ssp) as zf:
        zf.extractall(unpack)
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter()
        ex = CosimExecution.from_ssp_file(ssp_path=str(unpack), step_size=1_000_000)
        obs = CosimObserver.create_last_value()
        ex.add_observer(obs)
        if not ex.simulate_until(target_time=10_000_000_000):
            sys.exit(f"libcosim failed on {ssp}: {ex.status()}")
        best = min(best, (time.perf_counter() - t) / n * 1e6)
    x_end = obs.last_real_values(ex.slave_index_from_instance_name("mass"), [1])[0]
    return best, x_end


if __name__ == "__main__":
    main()
