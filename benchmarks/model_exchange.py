"""Model Exchange: our CVODE wrapper (cosim.master.slaves.model_exchange) against fmpy's own ME loop.

The Modelica Reference FMU VanDerPol (FMI 2.0 and 3.0 builds, tests/data/reference_fmus),
run as Model Exchange for 100 s with 10 ms output/communication intervals at relative
tolerance 1e-6, by ``fmpy.simulate_fmu(..., fmi_type='ModelExchange', solver='CVode')`` and
by our master (an in-process slave, ``isolate = "never"``), alternately, 5 rounds in one
process; the medians of wall time are compared, and the traces checked to agree to 1e-6.
Last line: ``speedup_vs_fmpy_me: <fmpy time / our time>`` (FMI 2.0; goal >= 1).
"""
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
REF = ROOT / "tests" / "data" / "reference_fmus"
from _bench import size  # noqa: E402

STOP, H, TOL, ROUNDS = size(100.0, 2.0), 0.01, 1e-6, size(5, 1)


def ours(fmu: Path):
    from cosim.master.execution.execution import Execution
    from cosim.master.system.spec import Experiment, System, SystemSpec
    spec = SystemSpec({"m": (str(fmu), {})}, (), Experiment(0.0, STOP, H, tolerance=TOL,
                                                            isolate="never"),
                      interfaces={"m": "model-exchange"})
    t = time.perf_counter()
    res = Execution(System(spec)).run()
    elapsed = time.perf_counter() - t
    assert res.status == "ok", res.reason
    return elapsed, res.recorder.as_dict()["m.x0"], res.solver_stats["m"]


def theirs(fmu: Path):
    import fmpy
    t = time.perf_counter()
    res = fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode",
                            stop_time=STOP, output_interval=H, relative_tolerance=TOL,
                            record_events=False, output=["x0"])
    return time.perf_counter() - t, res["x0"]


def main() -> None:
    print(f"VanDerPol, Model Exchange, {STOP:g} s, interval {H:g} s, rtol {TOL:g}, "
          f"{ROUNDS} rounds alternating")
    ratio2 = None
    for version in ("fmi2", "fmi3"):
        fmu = REF / version / "VanDerPol.fmu"
        ours(fmu), theirs(fmu)                   # warm up: extraction, imports, libraries
        t_ours, t_theirs = [], []
        for _ in range(ROUNDS):
            a, x_ours, stats = ours(fmu)
            b, x_theirs = theirs(fmu)
            t_ours.append(a)
            t_theirs.append(b)
        np.testing.assert_allclose(x_ours, x_theirs, rtol=1e-6, atol=1e-9)
        mo, mt = statistics.median(t_ours), statistics.median(t_theirs)
        print(f"{version}: ours {mo * 1e3:.1f} ms, fmpy {mt * 1e3:.1f} ms, ratio {mt / mo:.2f} "
              f"(CVODE steps {stats['steps']}, right-hand sides {stats['rhs_evaluations']})")
        if version == "fmi2":
            ratio2 = mt / mo
    print(f"speedup_vs_fmpy_me: {ratio2:.2f}")


if __name__ == "__main__":
    main()
