"""Jobs that instantiate FMUs, run by the tests in fresh processes (cosim.master.execution.case_pool).

PythonFMU 0.7.0 binaries corrupt the memory of the process that instantiates them
(late segfaults in unrelated code), so the pytest process itself never does.
"""
import math


def identify_design(args):
    """(fmu, parameters, frequencies, speed) -> [(f, k, c, residual)]."""
    from cosim.analysis.identify import identify
    from cosim.bus.jointdrive import JointDriver
    from cosim.analysis.linearize import settle
    fmu, params, freqs, speed = args
    out = []
    with JointDriver(fmu, parameters=params) as drv:
        settle(drv, speed)
        for f in freqs:
            r = identify(drv, f, speed_mps=speed)
            out.append((f, r.k_nm_per_rad, r.c_nms_per_rad, r.residual))
            settle(drv, speed)
    return out


def nan_input(fmu):
    """Feed NaN; return the error text (or 'no error')."""
    from cosim.bus.jointdrive import JointDriver
    with JointDriver(fmu) as drv:
        drv.start(0.0, 10.0)
        try:
            drv.step(math.nan, 0.0, 10.0, 1e-3)
        except Exception as exc:      # the test checks type and text
            return f"{type(exc).__name__}: {exc}"
    return "no error"


def trim_restore(fmu):
    """Identify at 0.5 Hz from a saved trim, twice, and once from a re-settled trim.

    Returns (saved, (k, c) restored ×2, (k, c) re-settled).
    """
    from cosim.analysis.identify import identify
    from cosim.bus.jointdrive import JointDriver
    from cosim.analysis.linearize import settle
    with JointDriver(fmu) as drv:
        settle(drv, 10.0)
        saved = drv.save_trim()
        runs = []
        for _ in range(2):
            r = identify(drv, 0.5, speed_mps=10.0)
            runs.append((r.k_nm_per_rad, r.c_nms_per_rad))
            drv.restore_trim()
        drv._trim = None                  # the re-settling path of FMUs without state get/set
        settle(drv, 10.0)
        r = identify(drv, 0.5, speed_mps=10.0)
        return saved, runs, (r.k_nm_per_rad, r.c_nms_per_rad)
