"""Joint FMUs driven through fmpy as black boxes: validity, small-signal stiffness, errors.

Every FMU instantiation runs in a fresh process (tests/cosim/fmujobs.py).
"""
import csv
import math

import pytest

from cosim.master.execution.case_pool import run_cases
from joint_model import Circuit, Settings, load_design, shipped_designs
from joint_model.smallsignal import dynamic_stiffness

from ..fmujobs import identify_design, nan_input, trim_restore
from ..util import cli

SPEED = 50 / 3.6
FREQS = (0.05, 0.5, 2.0, 10.0)


def test_built_fmus_validate(fmu_dir):
    from fmpy.validation import validate_fmu
    names = sorted(p.name for p in fmu_dir.glob("*.fmu"))
    assert {f"joint_{d}.fmu" for d in shipped_designs()} | {"joint_linear.fmu"} <= set(names)
    for p in fmu_dir.glob("*.fmu"):
        assert validate_fmu(str(p)) == [], p.name


@pytest.mark.slow
def test_small_signal_matches_closed_form(fmu_dir):
    """k(f), c(f) identified through fmpy within 1 % (of |K|) of the spec's closed form."""
    names = shipped_designs()
    cases = [(str(fmu_dir / f"joint_{n}.fmu"), {"friction_scale": 0.0}, FREQS, SPEED) for n in names]
    for name, rows in zip(names, run_cases(identify_design, cases, jobs=2)):
        assert not isinstance(rows, Exception), rows
        circuit = Circuit(load_design(name), Settings(friction_scale=0.0))
        for f, k, c, residual in rows:
            K = dynamic_stiffness(circuit, f, SPEED)
            got = complex(k, 2 * math.pi * f * c)
            assert abs(got - K) / abs(K) <= 0.01, (name, f, got, K)
            assert residual < 0.1


def test_linear_joint_identified_within_half_percent(fmu_dir):
    params = {"c_nms_per_rad": 7e3, "k_nm_per_rad": 2.5e5}
    (rows,) = run_cases(identify_design, [(str(fmu_dir / "joint_linear.fmu"), params, FREQS, 0.0)])
    assert not isinstance(rows, Exception), rows
    for f, k, c, _ in rows:
        assert k == pytest.approx(2.5e5, rel=5e-3), f
        assert c == pytest.approx(7e3, rel=5e-3), f


def test_saved_trim_state_restores_exactly(fmu_dir):
    (res,) = run_cases(trim_restore, [str(fmu_dir / "joint_B.fmu")])
    assert not isinstance(res, Exception), res
    saved, (first, second), resettled = res
    assert saved                                  # our FMUs declare canGetAndSetFMUstate
    # restoring the FMU state repeats the experiment bit for bit (rtol 1e-12: exact in practice)
    assert second == pytest.approx(first, rel=1e-12)
    # re-settling reaches the same trim within the settle tolerance (1e-3 per s): 0.1 %
    assert resettled == pytest.approx(first, rel=1e-3)


def test_nan_input_gives_fmi_error(fmu_dir):
    (text,) = run_cases(nan_input, [str(fmu_dir / "joint_B.fmu")])
    assert text.startswith("ModelError") and "discard" in text


def test_characteristic_cli_shapes(fmu_dir, tmp_path):
    """Mode 1 (A): plateau, no zero crossing at θ = 0; mode 2 (B): slope k through (0, c s)."""
    rows = {}
    for name in ("A", "B"):
        out = tmp_path / f"{name}.csv"
        r = cli("characteristic", "--joint", fmu_dir / f"joint_{name}.fmu", "--s", "0.1",
                "--theta-max-deg", "10", "--protocol", "ramp", "--csv", out,
                "--plot", tmp_path / f"{name}.png")
        assert r.returncode == 0, r.stderr
        rows[name] = [(float(a["s_radps"]), float(a["theta_rad"]), float(a["torque_nm"]))
                      for a in csv.DictReader(out.open())]
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
    pos = [(th, m) for s, th, m in rows["A"] if s > 0 and th > math.radians(1)]
    assert all(m > 0 for _, m in pos)
    assert max(m for _, m in pos) / min(m for _, m in pos) < 1.3           # plateau
    neg = [m for s, th, m in rows["A"] if s < 0 and th < -math.radians(1)]
    assert all(m < 0 for m in neg)                                         # odd in (θ, s)
    pos_b = [(th, m) for s, th, m in rows["B"] if s > 0 and th > math.radians(2)]
    slope = (pos_b[-1][1] - pos_b[0][1]) / (pos_b[-1][0] - pos_b[0][0])
    # the static stiffness of the closed form (../shared/specs/joint.md §7), independent of the
    # FMU: the ramp's slope from 2° to 10° was 3.153e4 vs 3.053e4 (+3.3 %: the lever arms and
    # the charge pressure change with θ); 6 % allowed
    from joint_model import Circuit, Settings, load_design
    from joint_model.smallsignal import dynamic_stiffness
    k_static = dynamic_stiffness(Circuit(load_design("B"), Settings()), 1e-4).real
    assert slope == pytest.approx(k_static, rel=0.06)


def test_characteristic_cli_errors(fmu_dir, tmp_path):
    r = cli("characteristic", "--joint", tmp_path / "missing.fmu")
    assert r.returncode == 2 and "no such FMU" in r.stderr
    r = cli("characteristic", "--joint", fmu_dir / "joint_A.fmu", "--joint-map", "torque_nm=Mz")
    assert r.returncode == 2 and "no variable 'Mz'" in r.stderr


def test_the_old_fmu_option_still_works_with_a_notice(fmu_dir, tmp_path):
    """--fmu, the joint's option before it was --joint in every command: same result."""
    old = cli("characteristic", "--fmu", fmu_dir / "joint_A.fmu", "--s", "0.1",
              "--csv", tmp_path / "old.csv")
    new = cli("characteristic", "--joint", fmu_dir / "joint_A.fmu", "--s", "0.1",
              "--csv", tmp_path / "new.csv")
    assert old.returncode == new.returncode == 0, old.stderr + new.stderr
    assert "--fmu is now --joint" in old.stderr and "--fmu is now" not in new.stderr
    assert (tmp_path / "old.csv").read_bytes() == (tmp_path / "new.csv").read_bytes()
