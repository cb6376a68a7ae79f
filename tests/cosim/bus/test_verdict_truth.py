"""The co-simulated verdict against independent truths (issue 41).

- The bus with our linear joint over a grid of loads, speeds and (c, k) against the
  eigenvalues of the project's own linear model (analysis.stability): the verdict word
  wherever |σ_max| > 0.02 1/s, σ within max(0.01 1/s, 10 %) of the least-damped eigenvalue,
  f within 2 % where it oscillates. The tolerances are the issue's; measured: σ within
  2.4e-3 1/s (the coupling's first-order error at 1 ms), f within 0.3 %.
- The five hydraulic designs at 1 ms and 0.5 ms: the same word, σ within max(0.02, 20 %)
  (measured: within 2.5e-3 1/s).
"""
import itertools

import numpy as np
import pytest

from cosim.analysis.stability import MapCase, eigenvalues
from cosim.analysis.verdict_run import run_with_verdict
from cosim.bus.system import RunOptions
from vehicle_model import load_case

#: (c [N m s/rad], k [N m/rad]) from 500 to 200 000 and 0 to 400 000; (2000, 400 000) at full
#: load and 75 km/h has a non-oscillatory least-damped mode (−0.081) beside an oscillation
#: (−0.149, 0.425 Hz); (50 000, 0) crosses σ = 0 between 60 and 75 km/h empty
CK = [(500, 0), (2000, 400000), (10000, 50000), (50000, 0), (200000, 200000), (3000, 100000)]
SPEEDS_KMH = (30, 45, 60, 75)


def _run(fmu_dir, joint, load, v_kmh, step_s=1e-3, params=()):
    opts = RunOptions(joint_fmu=str(fmu_dir / joint), vehicle_fmu=str(fmu_dir / "vehicle.fmu"),
                      load=load, speed_mps=v_kmh / 3.6, step_s=step_s, params=params,
                      isolate="never")
    return run_with_verdict(opts)


@pytest.mark.parametrize("load,c,k", [(load, c, k) for load in ("empty", "full") for c, k in CK])
def test_linear_joint_verdicts_match_the_linear_models_eigenvalues(fmu_dir, load, c, k):
    for v_kmh in SPEEDS_KMH:
        run = _run(fmu_dir, "joint_linear.fmu", load, v_kmh,
                   params=(f"joint.c_nms_per_rad={c}", f"joint.k_nm_per_rad={k}"))
        lead = eigenvalues(MapCase(load_case(load), c, k), v_kmh)[0]
        sigma, f = lead.real, abs(lead.imag) / (2 * np.pi)
        where = f"{load}, {v_kmh} km/h, c = {c}, k = {k}: {run.sentence} (eigenvalue {lead:.4f})"
        if abs(sigma) > 0.02:
            want = ("unstable", "jackknifed") if sigma > 0 else ("stable",)
            assert run.word in want, where
        v = run.verdict
        assert v is not None and v.word != "undetermined", where
        assert v.growth_rate_per_s == pytest.approx(sigma, abs=max(0.01, 0.1 * abs(sigma))), where
        if f > 0:
            assert v.mode == "oscillatory" and v.frequency_hz == pytest.approx(f, rel=0.02), where
        else:
            assert v.mode == "non-oscillatory", where


@pytest.mark.parametrize("design", ["A", "B", "Bhi", "C", "D"])
def test_hydraulic_designs_give_the_same_verdict_at_1_and_0_5_ms(fmu_dir, design):
    for load, v_kmh in itertools.product(("empty", "full"), (40, 60, 80)):
        coarse, fine = (_run(fmu_dir, f"joint_{design}.fmu", load, v_kmh, h)
                        for h in (1e-3, 5e-4))
        where = f"{design}, {load}, {v_kmh} km/h: {coarse.sentence} / {fine.sentence}"
        assert coarse.word == fine.word and coarse.word != "undetermined", where
        a, b = coarse.verdict.growth_rate_per_s, fine.verdict.growth_rate_per_s
        assert a == pytest.approx(b, abs=max(0.02, 0.2 * abs(b))), where
        assert coarse.verdict.mode == fine.verdict.mode, where


def test_joint_bhi_full_80_creeps_as_the_linear_models_real_eigenvalue(fmu_dir):
    """Bhi, full, 80 km/h: θ creeps to a new offset for the whole minute; the linear model
    with Bhi's equivalent (c, k) has a real eigenvalue +0.0058 1/s there: the verdict is that
    slow divergence (unstable, non-oscillatory, marginal), not 'undetermined' or a 0.0016 Hz
    'oscillation' (the fit's shape of the creep)."""
    import cosim
    from cosim.analysis.cases import build_case
    eq = cosim.linearize_joint(fmu_dir / "joint_Bhi.fmu", speed_kmh=80.0,
                               load="full").linearization.equivalent()
    lead = eigenvalues(build_case("full", eq.c_nms_per_rad, eq.k_nm_per_rad), 80.0)[0]
    run = _run(fmu_dir, "joint_Bhi.fmu", "full", 80)
    assert abs(lead.imag) < 1e-9 and 0 < lead.real < 0.01
    assert run.word == "unstable" and run.verdict.mode == "non-oscillatory"
    assert run.verdict.marginal
    assert run.verdict.growth_rate_per_s == pytest.approx(lead.real, abs=0.01)


@pytest.mark.parametrize("design, load, v_kmh", [("D", "front_empty_trailer_full", 80.0),
                                                 ("A", "empty", 60.0)])
def test_a_growth_that_bends_before_the_linear_limit_is_its_linear_mode(fmu_dir, design, load,
                                                                        v_kmh):
    """The hydraulic joint's damping falls with the amplitude, so a growth accelerates on its
    way to 1°: the pencil adds a fast term at the window's end (joint D: +1.06 1/s, 1.3 % of
    the peak but 0.8 % of the motion's rms) or a second pole of the mode's frequency (joint A:
    +0.259 1/s at 0.166 Hz). The verdict is the mode of the linear model with the joint's
    equivalent (c, k): σ within 10 %, f within 2 % (measured 1 % and 0.3 %)."""
    import cosim
    from cosim.analysis.cases import build_case
    eq = cosim.linearize_joint(fmu_dir / f"joint_{design}.fmu", speed_kmh=v_kmh,
                               load=load).linearization.equivalent()
    lead = eigenvalues(build_case(load, eq.c_nms_per_rad, eq.k_nm_per_rad), v_kmh)[0]
    v = _run(fmu_dir, f"joint_{design}.fmu", load, v_kmh).verdict
    assert v.mode == "oscillatory" and lead.real > 0
    assert v.growth_rate_per_s == pytest.approx(lead.real, rel=0.1)
    assert v.frequency_hz == pytest.approx(abs(lead.imag) / (2 * np.pi), rel=0.02)
