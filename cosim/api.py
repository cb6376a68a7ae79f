"""The public Python API: the handful of functions a user scripts (``import cosim``).

Every function validates its inputs like the matching CLI command and raises a
:class:`cosim.master.errors.CosimError` subclass for a user mistake.
"""
from __future__ import annotations

# every import inside the function that needs it: `cosim.run_bus` loads what a run needs and
# no more (the whole API at import cost a supplier's run 0.5 s, as much as its 60 000 steps)
from .bus.system import RunOptions


def __getattr__(name):
    if name == "MapRequest":                 # cosim.MapRequest, loaded on first use
        from .analysis.mapjob import MapRequest
        return MapRequest
    raise AttributeError(f"module 'cosim.api' has no attribute {name!r}")


def run_system_file(path, csv_path=None, plot_path=None) -> RunOutcome:
    """Run a system file (TOML or SSP 1.0) with the bus events available.

    Parameters
    ----------
    path : str or Path
        The system file; FMU paths in it are relative to its folder.
    csv_path, plot_path : str or Path, optional
        Where to write the CSV traces (+ JSON sidecar) and a PNG of the main traces.

    Returns
    -------
    RunOutcome
        ``.status`` ('ok', 'failed', 'interrupted'), ``.data()`` the recorded columns; for a
        bus system (the vehicle's θ recorded, a gust event) the verdict as ``buscosim run
        --system`` gives it (``.word``, ``.sentence``, ``.verdict``), in the sidecar too.
    """
    from .analysis.verdict_run import RunOutputs, run_system_with_verdict
    from .bus.run import plan_system, system_from_file
    from .master import System
    plan = plan_system(System(system_from_file(path)))
    return run_system_with_verdict(plan, RunOutputs(csv_path, plot_path))[0]


def run_bus(options: RunOptions | None = None, csv_path=None, plot_path=None,
            progress: bool = False, step_check: bool = False, **changes) -> RunOutcome:
    """Co-simulate the bus: vehicle FMU + joint FMU, a lateral gust on the trailer.

    Parameters
    ----------
    options : RunOptions, optional
        All options (SI units: ``speed_mps`` in m/s, ``stop_s`` in s, ``gust_n`` in N);
        default :class:`cosim.bus.system.RunOptions`.
    csv_path, plot_path : str or Path, optional
        Outputs, as for :func:`run_system_file`.
    progress : bool
        A progress bar of simulated seconds (``tqdm.auto``: a widget in Jupyter, text on a
        terminal); off by default.
    step_check : bool
        ``buscosim run --step-check``: the case again at half the step before the sidecar is
        written; how much σ, f and the peaks change in ``.step_check`` and the sidecar's
        ``step_check`` (a :class:`cosim.master.BuscosimWarning` when the step is too coarse).
    **changes
        Fields of :class:`RunOptions` to change, e.g. ``joint_fmu="fmus/joint_B.fmu"``;
        ``step_s="auto"`` is ``--step auto`` (the largest 1 ms × 2^-k that passes the check)
        and ``step_tolerance`` the change the check accepts (a fraction, default 0.01).

    Returns
    -------
    RunOutcome
        ``.status``, ``.data()``, and the verdict as ``buscosim run`` says it: ``.word``
        ('stable', 'unstable', 'jackknifed', 'undetermined', 'failed'), ``.sentence``,
        ``.verdict`` (σ ``growth_rate_per_s`` [1/s] and ``frequency_hz`` [Hz] of the
        least-damped mode, every identified mode in ``.modes``) and ``.joint_check``.

    Notes
    -----
    Isolation as ``buscosim run``: with ``isolate="auto"`` (the default) a run that holds an
    FMU we did not build goes whole to a supervised child process on the stepping core; a
    crash of that FMU is ``status == "failed"`` with the call named, never a dead
    interpreter (``isolate="always"``: each such FMU in a worker process, the same).
    ``isolate="never"`` runs every FMU in this interpreter: a crash in the stepping core's
    FMU calls is recovered (:func:`cosim.master.recover_crashes`): ``status == "failed"``
    with the call named and a ``BuscosimWarning`` that the FMU may have damaged this
    interpreter's memory; a crash elsewhere (loading, initialization, the Python loop) is
    the crash guard's of ``buscosim run --isolate never``: the partial pair is finished and
    the interpreter ends. A joint whose torque convention is in doubt also warns
    (:class:`cosim.master.BuscosimWarning`). The sandbox as ``buscosim run --sandbox``:
    ``sandbox="auto"`` (default), ``"on"``, ``"off"``, or a
    :class:`cosim.master.SandboxSettings` with allowances; each refusal is a notice and a
    ``BuscosimWarning``.
    """
    import dataclasses

    from .analysis.supervised_run import run_bus_api
    if isinstance(changes.get("sandbox"), str):          # sandbox="on": the mode alone
        from .master import SandboxSettings
        changes["sandbox"] = SandboxSettings(changes["sandbox"])
    from .analysis.step_check import STEP_TOLERANCE, StepChoice
    from .analysis.verdict_run import RunOutputs
    auto = isinstance(changes.get("step_s"), str) and changes["step_s"].strip().lower() == "auto"
    if isinstance(changes.get("step_s"), str) and not auto:
        from .master import ConfigError
        raise ConfigError(f"step_s = {changes['step_s']!r}: give the step in seconds (a number) "
                          "or 'auto' (the largest 1 ms x 2^-k that passes the step check)")
    if auto:
        del changes["step_s"]
    if "step_tolerance" in changes and not (step_check or auto):
        from .master import ConfigError
        raise ConfigError(f"step_tolerance = {changes['step_tolerance']!r} without a step "
                          "check: add step_check=True (or step_s='auto'), or leave it out")
    tolerance = changes.pop("step_tolerance", STEP_TOLERANCE)
    step = StepChoice(bool(step_check), auto, tolerance) if step_check or auto else None
    opts = dataclasses.replace(options or RunOptions(), **changes)
    return run_bus_api(opts, RunOutputs(csv_path, plot_path), progress, step).outcome


def critical_speed(load: str = "empty", c=0.0, k=0.0, c3=None, sets=(),
                   v_max_kmh: float = 300.0) -> CriticalSpeed:
    """Lowest speed [km/h] at which straight running loses stability (Routh–Hurwitz).

    Parameters
    ----------
    load : str
        Load case: empty, full, front_empty_trailer_full, front_full_trailer_empty.
    c, k : float or str
        Joint damping [N m s/rad] and stiffness [N m/rad]; text may carry units
        (``"15000 N*m/deg"``). The joint torque resists: M = c s + k θ.
    c3 : float, optional
        Trailer cornering stiffness [N/rad] (default Table 1, 152 kN/rad).
    sets : sequence of str
        ``NAME=VALUE`` overrides (Table 1 names or derived, e.g. ``"C1=-20%"``).
    v_max_kmh : float
        Upper end of the speed scan [km/h].

    Returns
    -------
    CriticalSpeed
        ``v_crit_kmh`` (None if stable up to ``v_max_kmh``), ``kind`` ('hopf' or
        'divergence'), ``frequency_hz``, ``eigenvalues`` at v_crit [1/s].
    """
    from .analysis.cases import build_case
    from .analysis.stability import critical_speed as _critical_speed
    return _critical_speed(build_case(load, c, k, sets), c3, v_max_kmh=v_max_kmh)


def stability_map(request: MapRequest | None = None, csv_path=None, plot_path=None,
                  **changes) -> MapOutput:
    """Stability map V0 × C3 with threshold families (paper Figs. 5–15).

    ``request`` (:class:`cosim.analysis.mapjob.MapRequest`) or its fields as
    keywords, e.g. ``load="full", c=1e4, vary=("k=0,1e4,2e4",)``.
    """
    import dataclasses
    from .analysis.mapjob import MapRequest, stability_map as _stability_map
    return _stability_map(dataclasses.replace(request or MapRequest(), **changes), csv_path,
                          plot_path)


def linearize_joint(fmu, joint_map: str = "", load: str = "empty", speed_kmh: float = 40.0,
                    params=(), amps_deg=(0.1,)) -> FmuLinearization:
    """Equivalent c [N m s/rad] and k [N m/rad] of a joint FMU at the critical-mode frequency.

    The joint is trimmed at θ = s = 0 and ``speed_kmh``, then identified at
    the critical-mode frequency of ``load`` and at 0.05 and 2 Hz, for each
    amplitude in ``amps_deg`` [deg]; the equivalent is the smallest amplitude's.
    ``.linearization.equivalent()`` has ``c_nms_per_rad`` and ``k_nm_per_rad``;
    ``params`` are ``NAME=VALUE`` texts with optional units. (``buscosim
    linearize`` scans more frequencies and amplitudes by default.)
    """
    from .analysis.linearize import linearize_fmu
    from .bus.jointdrive import JointSpec
    return linearize_fmu(JointSpec(str(fmu), joint_map, tuple(params)), load, speed_kmh,
                         (0.05, 2.0), list(amps_deg))


def compare_joints(fmus, out_dir, loads=("empty",), speeds_kmh=(40.0, 60.0),
                   vehicle_fmu: str = "fmus/vehicle.fmu", stop_s: float = 30.0) -> list[dict]:
    """Compare joint FMUs over loads × speeds; writes summary.csv and report.md to ``out_dir``.

    Returns one dict per joint × load × speed (verdict, growth rate σ [1/s],
    equivalent c, k, the map's critical speed [km/h], …).
    """
    from .studies.compare import run_compare
    from .studies.compare.cases import CompareStudy, make_joints
    study = CompareStudy(make_joints([str(f) for f in fmus]), tuple(loads),
                         tuple(float(v) for v in speeds_kmh), str(vehicle_fmu), float(stop_s))
    return run_compare(study, out_dir)
