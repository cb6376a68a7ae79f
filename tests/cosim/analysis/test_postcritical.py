"""Beyond the linear threshold (issue 14): limit cycles by shooting, Hopf criticality, safe gust.

The reference values are not pinned: the Hopf point comes from the eigenvalues (Routh–Hurwitz)
of the linear model, the cycles' amplitude law from Hopf theory (√|V − V_crit|), the branch
side from the sign of the first Lyapunov coefficient, and each orbit is checked against a
direct co-simulation through `run_bus` (the recorded run of `buscosim run`).
"""
import dataclasses
import math

import numpy as np
import pytest

from cosim.analysis.basin import safe_gust
from cosim.analysis.cases import build_case
from cosim.analysis.lyapunov import first_lyapunov, hopf_point
from cosim.analysis.periodic import Shooter, find_orbits, gust_grid
from cosim.analysis.stability import critical_speed
from cosim.bus.interface import VEHICLE_THETA
from cosim.bus.run import run_bus
from cosim.bus.system import RunOptions

from ..util import build_c_fmu

C, K = 5000.0, 20000.0          # the linear joint of the issue, N m s/rad and N m/rad
LIN = ("joint.c_nms_per_rad=5000", "joint.k_nm_per_rad=20000")
NEAR = (1.0, 0.3, 0.1)          # km/h below V_crit
GRID = gust_grid(8, 2e4, 6e5)   # kicks that reach 1°…40° near V_crit [N]


@pytest.fixture(scope="module")
def v_crit():
    return critical_speed(build_case("empty", C, K)).v_crit_kmh


def _opts(fmu_dir, joint, v_kmh, params, **changes):
    return RunOptions(joint_fmu=str(joint), vehicle_fmu=str(fmu_dir / "vehicle.fmu"),
                      speed_mps=v_kmh / 3.6, params=tuple(params), **changes)


def _orbits(fmu_dir, joint, speeds, params, grid=GRID):
    out = {}
    for v in speeds:
        with Shooter(_opts(fmu_dir, joint, v, params)) as sh:
            out[v] = find_orbits(sh, grid)[0]
    return out


@pytest.fixture(scope="module")
def magic_branch(fmu_dir, v_crit):
    """Linear joint, magic tyres: the orbits just below and above V_crit."""
    speeds = [v_crit - d for d in NEAR] + [v_crit + 0.3]
    return _orbits(fmu_dir, fmu_dir / "joint_linear.fmu", speeds,
                   LIN + ("vehicle.tyre=magic", "vehicle.mu=0.8"))


def _fit(orbits: dict, v_crit: float):
    """(exponent of amplitude ∝ |V − V_crit|^β, speed where the fitted amplitude² is 0)."""
    v = np.array(sorted(orbits))
    a = np.array([orbits[x][0].amplitude_deg for x in v])
    beta = np.polyfit(np.log(np.abs(v - v_crit)), np.log(a), 1)[0]
    slope, icpt = np.polyfit(v, a ** 2, 1)
    return beta, -icpt / slope


@pytest.mark.parametrize("a", [0.3, -0.2])
def test_first_lyapunov_coefficient_of_the_hopf_normal_form(a):
    # x' = −ω y + a r² x, y' = ω x + a r² y (+ quadratic terms that cancel in l1 here: none);
    # Kuznetsov's formula with |q| = 1 gives l1 = 2a/ω: sign and size
    w = 2.0

    def f(z):
        r2 = z[0] ** 2 + z[1] ** 2
        return np.array([-w * z[1] + a * r2 * z[0], w * z[0] + a * r2 * z[1]])
    l1, omega = first_lyapunov(f, np.zeros(2))
    assert omega == pytest.approx(w, rel=1e-9)
    # differences of a cubic polynomial: exact up to rounding (~1e-10 at h3 = 1e-2)
    assert l1 == pytest.approx(2 * a / w, rel=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("tyre", ["linear", "magic"])
def test_linear_joint_branch_starts_at_vcrit_like_sqrt_and_matches_lyapunov(fmu_dir, v_crit,
                                                                           tyre, magic_branch):
    if tyre == "magic":
        orbits = magic_branch
    else:
        speeds = [v_crit - d for d in NEAR] + [v_crit + 0.3]
        orbits = _orbits(fmu_dir, fmu_dir / "joint_linear.fmu", speeds, LIN)
    below = {v: o for v, o in orbits.items() if v < v_crit}
    assert all(len(o) == 1 and not o[0].stable and o[0].floquet > 1 for o in below.values())
    assert orbits[v_crit + 0.3] == []            # no bounded cycle (< 40°) above V_crit
    beta, v0 = _fit(below, v_crit)
    assert beta == pytest.approx(0.5, abs=0.1)
    assert v0 == pytest.approx(v_crit, abs=0.2)  # the co-simulated Hopf point
    # the cycles' period: that of the critical eigenvalue pair, 2π/ω (0.5 %)
    case = build_case("empty", C, K)
    case = dataclasses.replace(case, params=case.params.replace(tyre=tyre))
    hp = hopf_point(case)
    assert hp.kind == "subcritical" and hp.lyapunov_1 > 0       # unstable cycles below V_crit
    nearest = below[max(below)][0]
    assert nearest.period_s == pytest.approx(1 / hp.frequency_hz, rel=5e-3)


@pytest.mark.slow
def test_hydraulic_design_branch_direction_agrees_with_lyapunov(fmu_dir):
    from cosim.studies.case import Joint
    from cosim.studies.postcritical import PostcriticalStudy, hopf_of
    joint = Joint("joint_A", str(fmu_dir / "joint_A.fmu"))
    hopf = hopf_of(PostcriticalStudy(joint, vehicle_fmu=str(fmu_dir / "vehicle.fmu")))
    vc = hopf["v_crit_kmh"]
    orbits = _orbits(fmu_dir, fmu_dir / "joint_A.fmu", [vc - d for d in NEAR] + [vc + 0.3], (),
                     grid=gust_grid(8, 1e3, 6e5))
    below = {v: o for v, o in orbits.items() if v < vc}
    assert hopf["kind"] == "subcritical" and all(o and not o[0].stable for o in below.values())
    assert orbits[vc + 0.3] == []
    beta, v0 = _fit(below, vc)
    assert beta == pytest.approx(0.5, abs=0.1) and v0 == pytest.approx(vc, abs=0.2)


def _cycles(theta):
    """(peak |θ| between consecutive upward zero crossings, their periods) of a trace."""
    th = np.asarray(theta)
    up = np.nonzero((th[:-1] < 0) & (th[1:] >= 0))[0]
    peaks = [np.max(np.abs(th[a:b])) for a, b in zip(up, up[1:])]
    return np.degrees(peaks), np.diff(up) * 1e-3


@pytest.mark.slow
def test_an_unstable_orbit_is_held_by_a_direct_run_and_its_neighbours_leave(fmu_dir, v_crit,
                                                                          magic_branch):
    v = v_crit - 0.3
    orbit = magic_branch[v][0]
    params = LIN + ("vehicle.tyre=magic", "vehicle.mu=0.8")

    def run(gust_n):
        opts = _opts(fmu_dir, fmu_dir / "joint_linear.fmu", v, params, gust_n=gust_n,
                     stop_s=round(5.0 + 5 * orbit.period_s, 3))
        return _cycles(run_bus(opts).result.recorder.as_dict()[VEHICLE_THETA])
    peaks, periods = run(orbit.gust_n)
    # cycles 2 and 3 after the gust (the first still carries the damped modes): the orbit's
    # amplitude within 1 %, its period within 0.5 %
    assert peaks[1:3] == pytest.approx([orbit.amplitude_deg] * 2, rel=1e-2)
    assert periods[1:3] == pytest.approx([orbit.period_s] * 2, rel=5e-3)
    low, _ = run(0.97 * orbit.gust_n)
    high, _ = run(1.03 * orbit.gust_n)
    assert low[-1] < low[1] and high[-1] > high[1]             # it repels on both sides


@pytest.mark.slow
def test_a_stable_orbit_is_confirmed_by_a_long_direct_cosimulation(fmu_dir, v_crit, tmp_path):
    """Cubic damping c3 s³ (a test FMU without state get/set: every kick restarts it)."""
    fmu = build_c_fmu(tmp_path, "cubic_joint")
    v, params = v_crit + 1.0, ("joint.c3_nms3_per_rad3=1e5",)
    with Shooter(_opts(fmu_dir, fmu, v, params)) as sh:
        assert not sh.restores_state
        (orbit,), _ = find_orbits(sh, gust_grid(7, 1e4, 4e5))
    assert orbit.stable and 0 < orbit.floquet < 1

    def run(gust_n, periods):
        opts = _opts(fmu_dir, fmu, v, params, gust_n=gust_n,
                     stop_s=round(5.0 + periods * orbit.period_s, 3))
        return _cycles(run_bus(opts).result.recorder.as_dict()[VEHICLE_THETA])
    peaks, periods = run(orbit.gust_n, 20)
    assert peaks[-5:] == pytest.approx([orbit.amplitude_deg] * 5, rel=1e-2)
    assert periods[-5:] == pytest.approx([orbit.period_s] * 5, rel=5e-3)
    a = orbit.amplitude_deg                   # from inside and outside the motion moves to it
    inside, _ = run(0.4 * orbit.gust_n, 12)
    outside, _ = run(2.0 * orbit.gust_n, 12)
    assert inside[1] < inside[-1] < a < outside[-1] < outside[1]


@pytest.mark.slow
def test_the_safe_gust_falls_to_zero_towards_vcrit_and_bounds_at_the_unstable_cycle(
        fmu_dir, v_crit, magic_branch):
    params = LIN + ("vehicle.tyre=magic", "vehicle.mu=0.8")
    safe = {}
    for d in (3.0, 1.0, 0.1, -0.3):
        with Shooter(_opts(fmu_dir, fmu_dir / "joint_linear.fmu", v_crit - d, params)) as sh:
            safe[d] = safe_gust(sh, find_orbits(sh, GRID)[1])
    assert safe[3.0] > safe[1.0] > safe[0.1] > 0 and safe[0.1] < 0.35 * safe[3.0]
    assert safe[-0.3] == 0.0                     # above V_crit straight running is unstable
    # just below V_crit the basin ends at the unstable cycle's kick (bisection: 1 %)
    assert safe[0.1] == pytest.approx(magic_branch[v_crit - 0.1][0].gust_n, rel=2e-2)
    assert math.isfinite(safe[3.0])


@pytest.mark.slow
def test_postcritical_command_writes_every_result_and_resumes(fmu_dir, tmp_path, cluster):
    import csv
    import json

    from ..util import cli
    out = tmp_path / "pc"
    args = ("postcritical", "--joint", fmu_dir / "joint_linear.fmu", "--vehicle",
            fmu_dir / "vehicle.fmu", "--param", "c_nms_per_rad=5000", "--param",
            "k_nm_per_rad=20000 N*m/rad", "--tyre", "magic", "--mu", "0.8", "--speeds-kmh",
            "45,55", "--gusts-n", "2e4:6e5:6", "--workers", "2", "--out", out)
    r = cli(*args)
    assert r.returncode == 0, r.stderr
    hopf = json.loads((out / "hopf.json").read_text())
    vc = critical_speed(build_case("empty", C, K)).v_crit_kmh
    assert hopf["v_crit_kmh"] == pytest.approx(vc, abs=0.02)   # identified c, k: 0.1 %
    assert hopf["kind"] == "subcritical" and hopf["lyapunov_1"] > 0
    assert hopf["branch_side"] == "below" and hopf["agrees_with_lyapunov"] is True
    rows = list(csv.DictReader((out / "branches.csv").open()))
    assert rows and list(rows[0]) == ["design", "load", "speed_kmh", "amplitude_deg",
                                      "period_s", "floquet_max", "stable", "kick_gust_n"]
    assert {r["stable"] for r in rows} == {"False"}
    assert all(float(r["speed_kmh"]) < vc for r in rows)
    safe = list(csv.DictReader((out / "safe_gust.csv").open()))
    assert len(safe) == 8                       # 2 speeds + V_crit ± (0.1, 0.3, 1) km/h
    assert all(float(s["max_safe_gust_n"]) == 0.0 for s in safe if float(s["speed_kmh"]) > vc)
    report = (out / "report.md").read_text()
    assert "subcritical" in report and "starts a jackknife oscillation" in report
    assert (out / "bifurcation.png").stat().st_size > 10000 and (out / "report.html").exists()
    # report.html draws the cycles interactively: every unstable cycle of branches.csv
    html = (out / "report.html").read_text()
    figure = json.loads(html.split('id="chart-data">', 1)[1].split("</script>", 1)[0])[0]
    cycles = next(t for t in figure["data"] if t["name"] == "unstable cycle")
    assert len(cycles["x"]) == len(rows)
    again = cli(*args)
    assert again.returncode == 0 and "8 of 8 speeds done before" in again.stderr, again.stderr
    # the same study on a real cluster of separate processes (issue 23): the same results
    remote = cli(*args[:-4], "--scheduler", cluster[0], "--out", tmp_path / "pcr")
    assert remote.returncode == 0, remote.stderr
    for name in ("branches.csv", "safe_gust.csv"):
        assert (tmp_path / "pcr" / name).read_bytes() == (out / name).read_bytes(), name
    bad = cli("postcritical", "--joint", fmu_dir / "joint_linear.fmu", "--load", "heavy",
              "--speeds-kmh", "0", "--vehicle", fmu_dir / "vehicle.fmu", "--out", tmp_path / "b")
    assert bad.returncode == 2 and "--load 'heavy'" in bad.stderr and "--speeds-kmh" in bad.stderr


@pytest.mark.slow
def test_compare_gains_a_postcritical_section(fmu_dir, tmp_path):
    import csv

    from ..util import cli
    out = tmp_path / "cmp"
    r = cli("compare", "--no-step-check", fmu_dir / "joint_linear.fmu", "--vehicle", fmu_dir / "vehicle.fmu",
            "--param", "joint_linear.c_nms_per_rad=5000", "--param",
            "joint_linear.k_nm_per_rad=20000", "--loads", "empty", "--speeds-kmh", "45,55",
            "--stop-time", "20", "--postcritical", "--out", out)
    assert r.returncode == 0, r.stderr
    rows = {float(x["speed_kmh"]): x for x in csv.DictReader((out / "postcritical.csv").open())}
    vc = critical_speed(build_case("empty", C, K)).v_crit_kmh
    assert float(rows[45.0]["v_crit_kmh"]) == pytest.approx(vc, abs=0.05)
    assert rows[45.0]["kind"] == "subcritical" and float(rows[45.0]["max_safe_gust_n"]) > 0
    assert float(rows[55.0]["max_safe_gust_n"]) == 0.0         # above V_crit
    report = (out / "report.md").read_text()
    assert "## Post-critical" in report and "Reading the safe gust" in report
    assert "Tyres: linear." in report


def test_a_postcritical_cell_says_each_cycle_s_stability_and_the_gust_s_scale():
    """'327 kN; cycle 24.51°' did not say the cycle bounds the basin (issue 33, item 10)."""
    from cosim.studies.compare.post import _cell
    row = {"status": "ok", "max_safe_gust_n": 327e3, "cycles_deg": "24.51;3.2",
           "cycles_stable": "False;True"}
    assert _cell(row) == ("safe gust 327 kN (×327 the paper's); unstable cycle ±24.5°; "
                          "stable cycle ±3.2°")
    assert _cell(dict(row, max_safe_gust_n=0.0, cycles_deg="", cycles_stable="")) == \
        "safe gust 0 (straight running unstable)"


@pytest.mark.slow
def test_a_fold_of_stable_and_unstable_cycles_is_located(fmu_dir, v_crit, tmp_path):
    """Cubic damping: the stable branch grows until it meets an unstable cycle (the geometric
    nonlinearity) and both vanish; the fold task's bisection in speed brackets that speed."""
    from cosim.studies.case import Case, Fmu
    from cosim.studies.case import Joint
    from cosim.studies.postcritical import fold_task
    FOLD_GRID = (8, 1e5, 1.5e6)                # both cycles need kicks of 0.3–0.6 MN here
    fmu = build_c_fmu(tmp_path, "cubic_joint")
    params = ("joint.c3_nms3_per_rad3=1e5",)
    joint = Joint("cubic", str(fmu), "", ("c3_nms3_per_rad3=1e5",))
    inputs = {"load": "empty", "vehicle_params": [], "grid": list(FOLD_GRID)}
    lo, hi = v_crit + 14.5, v_crit + 16.5
    n = {v: len(_orbits(fmu_dir, fmu, [v], params, gust_grid(*FOLD_GRID))[v]) for v in (lo, hi)}
    assert n == {lo: 2, hi: 0}                 # a stable + an unstable cycle, then none
    fold = fold_task(Case("postcritical-fold", joint, Fmu(str(fmu_dir / "vehicle.fmu")),
                          dict(inputs, bracket=[[lo, 2], [hi, 0]], tol_kmh=0.25)))
    a, b = fold["bracket_kmh"]
    assert lo < a < b < hi and b - a <= 0.25
    stable = sorted(o["stable"] for o in fold["orbits"])
    assert stable == [False, True]             # the pair that meets at the fold


@pytest.mark.slow
def test_postcritical_step_check_near_the_hopf_point(fmu_dir, tmp_path):
    """Issue 35: the speeds within 0.3 km/h of V_crit again at 0.5 ms; near the Hopf point the
    cycle amplitude (∝ √(V_hopf − V)) is the number the step moves most."""
    import json

    from ..util import cli
    out = tmp_path / "pc"
    r = cli("postcritical", "--joint", fmu_dir / "joint_linear.fmu", "--vehicle",
            fmu_dir / "vehicle.fmu", "--param", "c_nms_per_rad=5000", "--param",
            "k_nm_per_rad=20000", "--speeds-kmh", "40", "--gusts-n", "1e3:1.5e6:8",
            "--step-check", "--out", out, "--workers", "2")
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "hopf.json").read_text())
    checks = summary["step_check"]
    # the co-simulated Hopf point lies above V_crit by a first-order coupling error: halving
    # the step brings it closer, Richardson closer still (measured +0.0131, +0.0077, +0.0024
    # km/h above V_crit = 50.489 km/h)
    hp = summary["step_check_hopf"]
    vc = hp["v_crit_kmh"]
    assert abs(hp["v_hopf_cosim_half_kmh"] - vc) < abs(hp["v_hopf_cosim_kmh"] - vc)
    assert abs(hp["extrapolated_kmh"] - vc) < abs(hp["v_hopf_cosim_kmh"] - vc) / 2
    assert len(checks) == 4 and all(c["step_s"] == 1e-3 for c in checks)   # V_crit ± 0.1, 0.3
    amp = [c for c in checks if "amplitude_deg" in c["changes"]]
    assert amp and all(c["changes"]["amplitude_deg"] > 0 for c in amp)
    assert r.stdout.count("step check: ") == 5            # four speeds and the Hopf point
    assert "**Step check:**" in (out / "report.md").read_text().split("## What it means")[0]


def test_a_kick_asked_again_is_the_motion_followed_before(fmu_dir, v_crit):
    """The shooter's kicks asked for again (fewer crossings, the same gust and time limit)
    come from the motion already followed, without a step, and equal a fresh shooter's."""
    params, v = LIN, v_crit - 1.0
    gusts = (3e4, 2e6)              # one that returns, one that escapes (a 60° jackknife)
    with Shooter(_opts(fmu_dir, fmu_dir / "joint_linear.fmu", v, params)) as sh:
        long = [sh.kick(g, crossings=10, max_periods=12.0) for g in gusts]
        k = sh.session.k
        again = [sh.kick(g, crossings=4, max_periods=12.0) for g in gusts]
        assert sh.session.k == k                        # no step: the kicks were known
        assert sh.kick(gusts[0], crossings=4, max_periods=6.0) is not again[0]
        assert sh.session.k != k                        # another time limit: followed
    with Shooter(_opts(fmu_dir, fmu_dir / "joint_linear.fmu", v, params)) as fresh:
        assert again == [fresh.kick(g, crossings=4, max_periods=12.0) for g in gusts]
        assert long == [fresh.kick(g, crossings=10, max_periods=12.0) for g in gusts]
    assert again[0].end == "crossings" and len(again[0].times_s) == 4
    assert long[1].end == again[1].end == "escaped"


def test_a_kick_asked_for_more_crossings_goes_on_from_where_it_stopped(fmu_dir, v_crit):
    """A kick followed to 4 crossings, then asked for 10, is carried on from the saved state
    at its stop: the fresh shooter's 10-crossing kick, for fewer steps than following it."""
    params, v = LIN, v_crit - 1.0
    gusts = (3e4, 2e6)              # one that returns, one that escapes
    opts = _opts(fmu_dir, fmu_dir / "joint_linear.fmu", v, params)
    with Shooter(opts) as sh, Shooter(opts) as fresh:
        short = [sh.kick(g, crossings=4) for g in gusts]
        steps = []
        for g in gusts:
            k0, f0 = sh.session.k, fresh.session.k
            assert sh.kick(g, crossings=10) == fresh.kick(g, crossings=10)
            steps.append((sh.session.k - k0, fresh.session.k - f0))
    assert short[0].end == "crossings" and short[1].end == "escaped"
    # the returning kick: only the steps after the 4th crossing's chunk are new (restore
    # counts k from the saved state, so the carried-on kick's k moved less than the fresh one)
    carried, followed = steps[0]
    assert 0 < carried < followed
    assert steps[1][0] == 0         # the escape is known: no step at all


class _FakeShooter:
    """F(ln g) from a formula: the growth of a kick is F where it returns, +clip where it
    escapes (g ≥ ``escape_n``); counts the kicks."""

    def __init__(self, f, escape_n):
        self.f, self.escape_n, self.kicks, self.speed_kmh = f, escape_n, [], 40.0

    def kick(self, g, crossings=4, **_):
        from cosim.analysis.periodic import Kick
        self.kicks.append(g)
        if g >= self.escape_n:
            return Kick(g, (), (), (), "escaped")
        a2 = 0.1
        return Kick(g, (0.0, 5.0, 10.0, 15.0), (1.0, 1.0, 1.0), (0.2, a2, a2 * math.exp(self.f(
            math.log(g)))), "crossings")


def test_the_escape_edge_as_a_jump_of_f_ends_the_bracket_early():
    """Where F stays at −1 up to the escape (a jump, no cycle), the edge bracket is given up
    once it is 1e-4 wide in ln g (Brent on the jump takes 20 kicks to 1e-6); a steep but
    continuous root just below the escape (slope 50 per ln g) is still found to |F| < 1e-4."""
    from cosim.analysis.periodic import JUMP_WIDTH, _root_kick
    edge = 6.5e5
    jump = _FakeShooter(lambda lg: -1.0, edge)
    lo, hi = jump.kick(edge * 0.97), jump.kick(edge * 1.01)
    assert _root_kick(jump, lo, hi) is None
    assert len(jump.kicks) - 2 < 14
    assert math.log(min(g for g in jump.kicks if g >= edge)) \
        - math.log(max(g for g in jump.kicks if g < edge)) < JUMP_WIDTH
    g_star = edge * 0.995
    steep = _FakeShooter(lambda lg: 50.0 * (lg - math.log(g_star)), edge)
    k = _root_kick(steep, steep.kick(edge * 0.97), steep.kick(edge * 1.01))
    assert k is not None and abs(k.growth()) < 1e-4
    assert k.gust_n == pytest.approx(g_star, rel=1e-6)    # Brent's xtol in ln g


def test_find_orbits_follows_no_kick_twice(fmu_dir, v_crit):
    """Brent's first evaluations are its bracket's ends: the kicks already followed (their
    gusts through exp(log(g)) are not followed again)."""
    with Shooter(_opts(fmu_dir, fmu_dir / "joint_linear.fmu", v_crit - 0.3, LIN)) as sh:
        followed = []
        follow = sh._follow
        sh._follow = lambda g, *a: followed.append(g) or follow(g, *a)
        orbits, _ = find_orbits(sh, GRID)
    assert orbits                                   # a bracket was refined
    assert len(followed) == len(set(followed))


def test_a_kick_stops_stepping_near_its_last_crossing(fmu_dir, v_crit, monkeypatch):
    """Once the period is known the chunks end just past the last crossing wanted: the same
    kick as with whole chunks of FOLLOW_CHUNK steps, for fewer steps past its end."""
    from cosim.analysis import follow
    opts = _opts(fmu_dir, fmu_dir / "joint_linear.fmu", v_crit - 1.0, LIN)

    def kicks():
        with Shooter(opts) as sh:
            k0 = sh.session.k
            got = [sh.kick(g, crossings=c) for g, c in ((3e4, 4), (1e5, 6))]
            return got, sh.session.k - k0
    near, steps_near = kicks()
    monkeypatch.setattr(follow.Follow, "steps_to_end",
                        lambda self, time_s: follow.FOLLOW_CHUNK)
    whole, steps_whole = kicks()
    assert near == whole
    assert steps_near < steps_whole


def test_a_kick_is_the_same_in_chunks_of_any_size(fmu_dir, v_crit, monkeypatch):
    """The rows are looked at as if step by step: a kick that returns, one carried on and one
    that escapes are the same followed 256 or 4096 steps at a time (the chunk size sets
    only how many steps go past an escape unlooked at)."""
    from cosim.analysis import follow
    opts = _opts(fmu_dir, fmu_dir / "joint_linear.fmu", v_crit - 1.0, LIN)

    def kicks(chunk):
        monkeypatch.setattr(follow, "FOLLOW_CHUNK", chunk)
        with Shooter(opts) as sh:
            return [sh.kick(g, crossings=c) for g, c in ((3e4, 4), (2e6, 4), (3e4, 8))]
    small, large = kicks(256), kicks(4096)
    assert small == large
    assert [k.end for k in large] == ["crossings", "escaped", "crossings"]


def test_every_fmu_state_a_shooter_takes_is_given_back(fmu_dir, v_crit, monkeypatch):
    """The saved straight running and the kicks' end states (for carrying them on) are freed
    (fmi2FreeFMUstate), each once, before the instances: a study of many speeds keeps none."""
    from cosim.master.slaves.fmi2 import Fmi2Slave
    taken, freed, alive = [], [], []
    get, free, close = Fmi2Slave.get_state, Fmi2Slave.free_state, Fmi2Slave.close
    monkeypatch.setattr(Fmi2Slave, "get_state",
                        lambda self: taken.append(get(self)) or taken[-1])
    monkeypatch.setattr(Fmi2Slave, "free_state", lambda self, st: (
        freed.append(st), alive.append(self.health), free(self, st)))
    monkeypatch.setattr(Fmi2Slave, "close", lambda self: (
        alive.append("closed"), close(self)))
    with Shooter(_opts(fmu_dir, fmu_dir / "joint_linear.fmu", v_crit - 1.0, LIN)) as sh:
        for g in (3e4, 6e4, 3e4):
            sh.kick(g, crossings=4)
        sh.kick(3e4, crossings=8)              # carried on: its end state used up
        sh.kick(2e6, crossings=4)              # escapes: no end state kept
    assert len(taken) >= 6                      # trim + two kicks, two FMUs each
    assert sorted(map(id, freed)) == sorted(map(id, taken))
    assert "closed" not in alive[:len(freed)]  # freed before the instances were
