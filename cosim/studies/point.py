"""One task of the engine (a sweep point, a compare case, …): its analysis on local FMU files
(run on a local or Dask worker, or in a child process); the task is a
:class:`cosim.studies.case.Case`.

``python -m cosim.studies.point`` reads the case as JSON (:meth:`Case.as_dict`) on stdin and
writes the result JSON on stdout: the isolated form used with ``--point-timeout`` (a crash or
a hang of an FMU then costs that point only).
"""
from __future__ import annotations

import json
import os
import socket
import sys
import time
from pathlib import Path
from ..bus.metrics import GROWTH_RATE


#: the tasks of the studies that run on the engine: analysis -> "module:function"
TASKS = {"compare-identify": ".compare.tasks:identify_task",
         "compare-gust": ".compare.tasks:gust_task",
         "postcritical-speed": ".postcritical.study:speed_task",
         "postcritical-fold": ".postcritical.study:fold_task",
         "tune-trial": ".tune.trial:trial_task"}


def fmu_files(case) -> list[str]:
    """The FMU files a case runs: its joint's and its vehicle's."""
    return [str(p) for p in dict.fromkeys(f.path for f in case.fmus())]


#: where a sweep's joint map is written (said by the convention checks)
SWEEP_MAP_OPTION = "the sweep file's joint_map"


def evaluate(case) -> dict:
    """The analysis of one case (:class:`cosim.studies.case.Case`, its FMUs' paths local)."""
    from ..master import loop_cpu_total
    t0, cpu0 = time.perf_counter(), loop_cpu_total()
    analysis = case.analysis
    out = {"status": "ok", "worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        if analysis == "gust":
            out.update(_gust(case, case.inputs["options"], case.inputs["point"]))
        elif analysis in ("linearize", "critical-speed"):
            out.update(_linearize(case, case.inputs["options"], case.inputs["point"],
                                  analysis == "critical-speed"))
        elif analysis in TASKS:
            import importlib
            module, func = TASKS[analysis].split(":")
            out.update(getattr(importlib.import_module(module, __package__), func)(case))
    except Exception as exc:                       # recorded as the point's failure
        out.update(status="failed", error=f"{type(exc).__name__}: {exc}")
    out["wall_s"] = time.perf_counter() - t0
    out["loop_cpu_s"] = loop_cpu_total() - cpu0     # its runs' step loops (the study's floor)
    return out


def _params(p: dict) -> tuple:
    return tuple(f"{k}={v}" for k, v in p["params"].items())


def _gust(case, opts, p) -> dict:
    from ..analysis.verdict_run import run_with_verdict
    from ..bus.system import RunOptions
    ro = RunOptions(joint_fmu=case.joint.fmu, vehicle_fmu=case.vehicle.path,
                    joint_map=case.joint.joint_map, joint_map_option=SWEEP_MAP_OPTION,
                    load=p["load"],
                    speed_mps=p["speed_kmh"] / 3.6, stop_s=opts["stop_s"], step_s=opts["step_s"],
                    gust_n=opts["gust_n"], gust_at_s=opts["gust_at_s"],
                    params=tuple(f"joint.{a}" for a in _params(p)))
    run = run_with_verdict(ro)
    v = run.verdict
    checked = {}
    if opts.get("step_check"):
        from ..analysis.step_check import check_at_half
        check = check_at_half(ro, run)
        checked = {"step_check": check.sentence(), "step_fine": check.fine}
    res = {"verdict": run.word, "sentence": run.sentence, "run_status": run.outcome.status,
           "mode": v.mode if v else None, "marginal": v.marginal if v else None,
           GROWTH_RATE.name: v.growth_rate_per_s if v else None,
           "frequency_hz": v.frequency_hz if v else None, **checked}
    if run.joint_check and run.joint_check.warning:
        res["joint_check"] = run.joint_check.text
    from ..master import warnings_in
    if warnings_in(run.outcome.notices):           # outputs likely wrong, every status OK
        res["run_warning"] = "; ".join(warnings_in(run.outcome.notices))
    if run.word == "failed":
        res.update(status="failed", error=run.sentence)
    return res


def _linearize(case, opts, p, with_vcrit: bool) -> dict:
    from ..analysis.cases import identified_case
    from ..analysis.linearize import linearize_fmu
    from ..analysis.stability import critical_speed
    from ..bus.conventions import joint_problem
    from ..bus.jointdrive import JointSpec
    joint = JointSpec(case.joint.fmu, case.joint.joint_map, _params(p))
    lin = linearize_fmu(joint, p["load"], p["speed_kmh"], (0.05, 2.0), [opts["amp_deg"]])
    eq = lin.linearization.equivalent()
    res = {"c_nms_per_rad": eq.c_nms_per_rad, "k_nm_per_rad": eq.k_nm_per_rad,
           "f_eq_hz": eq.frequency_hz}
    check = joint_problem(Path(case.joint.fmu).name, eq.c_nms_per_rad, eq.k_nm_per_rad,
                          case.joint.joint_map, SWEEP_MAP_OPTION)
    if check and check.warning:
        res["joint_check"] = check.text
    if with_vcrit:
        cs = critical_speed(identified_case(p["load"], eq.c_nms_per_rad, eq.k_nm_per_rad),
                            v_max_kmh=opts["v_max_kmh"])
        res.update(v_crit_kmh=cs.v_crit_kmh, kind=cs.kind,
                   word="stable" if cs.v_crit_kmh is None or p["speed_kmh"] < cs.v_crit_kmh
                   else "unstable")
    return res


# ---------------------------------------------------------------- a supplier's case, forked
# A case of an FMU we did not build runs in a supervised fork (cosim.master's run_in_child),
# every FMU in it on the stepping core: its crash or hang fails that case -- "joint (x.fmu):
# the FMU crashed with signal 11 (SIGSEGV) in fmi2DoStep(t = 2 s, h = 0.001 s)" -- never the
# worker, the point process or the study, for the cost of a fork instead of one pipe round
# trip per FMU call. Our own FMUs run where the case runs.
_INFOS: dict = {}


def _info(path):
    """The model info of ``path``, read once per worker (None if it cannot be read: the case
    itself then says what is wrong)."""
    from ..master import load_model_info
    if path not in _INFOS:
        try:
            _INFOS[path] = load_model_info(path, accept_problems=True)
        except Exception:
            _INFOS[path] = None
    return _INFOS[path]


def sandbox_of(case):
    """The case's sandbox settings (the engine's, sent with the case)."""
    from ..master import SandboxSettings
    given = case.sandbox or {}
    return SandboxSettings(**{k: tuple(v) if isinstance(v, list) else v
                              for k, v in given.items()})


def needs_fork(case) -> bool:
    """True if the case runs an FMU we did not build (``--isolate auto``'s rule), or every
    case is to be confined (``--sandbox on``)."""
    from ..master import built_by_us, sandbox_mode_of
    if sandbox_mode_of(sandbox_of(case)) == "on":
        return True
    for path in fmu_files(case):
        info = _info(path)
        if info is not None and not built_by_us(info):
            return True
    return False


def run_forked(case) -> dict:
    """:func:`evaluate` of ``case`` in a supervised child; its result, or the failure."""
    from ..analysis.supervised_run import in_supervised_child
    from ..master import confinement_for, extracted
    t0 = time.perf_counter()
    named = _named_infos(case)
    for _, info in named:                  # once in the worker, not in every child
        extracted(info)
    _warm_up(case)
    writes = [case.trace] if case.trace else []        # its trace, if it writes one
    confinement, notice = confinement_for(sandbox_of(case), [i for _, i in named],
                                          case.files_read(), writes)
    end, result = in_supervised_child(lambda: evaluate(case), named, 0.0, _step_s(case),
                                      confinement)
    said = [notice] if notice else []
    said += list(end.refusals)
    if result is not None:
        if said:
            result["sandbox_notices"] = said
        return result
    error = end.verdict("the case's process")[1]
    return {"status": "failed", "error": error, "wall_s": time.perf_counter() - t0,
            **({"sandbox_notices": said} if said else {})}


def _warm_up(case) -> None:
    """The modules the case's analysis imports and the master's warm-up, in the worker
    (our code only), so that each forked child starts warm."""
    import importlib

    from ..master import load_model_info, warm_up
    warm_up()
    for path in fmu_files(case):            # the model descriptions, as the run reads them
        try:
            load_model_info(path)
        except Exception:                        # the case itself says what is wrong
            pass
    analysis = case.analysis
    modules = [TASKS[analysis].split(":")[0]] if analysis in TASKS else []
    for name in ["..analysis.verdict_run", "..analysis.linearize", "..bus.run"] + modules:
        importlib.import_module(name, __package__)


def _named_infos(case) -> list:
    from ..bus.interface import JOINT, VEHICLE
    files = {VEHICLE: case.vehicle and case.vehicle.path,
             JOINT: case.joint and case.joint.fmu}
    return [(name, _info(path)) for name, path in files.items() if path and _info(path)]


def _step_s(case) -> float:
    """The case's step (a sweep's options, a post-critical step check's; default 1 ms)."""
    options = case.inputs.get("options") or {}
    return float(options.get("step_s") or case.inputs.get("step_s") or 1e-3)


def main() -> None:
    from ..master import die_with_parent
    die_with_parent()                # it is in a session of its own: no signal reaches it
    from .case import Case
    case = Case.from_dict(json.loads(sys.stdin.read()))
    result = run_forked(case) if needs_fork(case) else evaluate(case)
    sys.stdout.write(json.dumps(result, default=lambda x: None if x != x else x))
    sys.stdout.flush()
    from ..master import exit_process
    exit_process(0)


if __name__ == "__main__":
    main()

