"""The qualitative claims of the paper's section 3.2, checked with numbers from this model.

Each claim is evaluated from critical speeds (lowest V0 of lost stability) of
the linear model; a verdict is "yes" when our numbers support it and
"CONTRADICTED" otherwise. Nothing is tuned to agree. The quantitative words
of the paper ("scarcely", "strongly") are given explicit thresholds, printed
with each claim.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..analysis.cases import apply_value, build_case
from .paper import C_HIGH, C_LOW
from ..analysis.stability import DIVERGENCE, HOPF, STABLE, MapCase, classify_grid, critical_speed, \
    eigenvalues, thresholds

V_MAX = 300.0


class Claim(NamedTuple):
    text: str
    holds: bool
    numbers: str


def _vc(case: MapCase, c3: float | None = None) -> float:
    """Critical speed [km/h]; V_MAX when stable up to it."""
    res = critical_speed(case, c3, v_max_kmh=V_MAX)
    return V_MAX if res.v_crit_kmh is None else res.v_crit_kmh


def _fmt(values) -> str:
    return "/".join("stable" if v >= V_MAX else f"{v:.1f}" for v in values)


def _sweep(case, name, values, c3=None):
    return [_vc(apply_value(case, name, v), c3) for v in values]


def _speed_monotone() -> Claim:
    worst, where = 0, ""
    for load in ("empty", "full", "front_empty_trailer_full"):
        for c, k in ((0, 0), (C_LOW, 0), (C_HIGH, 0), (C_LOW, 3e4), (C_LOW, 1e6)):
            kinds = classify_grid(build_case(load, c, k), np.linspace(1, 150, 597),
                                  np.linspace(50e3, 300e3, 51))
            flips = np.sum(np.diff((kinds == STABLE).astype(int), axis=0) != 0, axis=0)
            if flips.max() > worst:
                worst, where = int(flips.max()), f" ({load}, c = {c:g}, k = {k:g})"
    return Claim("Increasing V0 is always destabilizing (stability, once lost along V0, is not "
                 "regained), 3 loads x 5 joints x C3 50-300 kN/rad",
                 worst <= 1, f"max. number of stability changes along V0 (1-150 km/h): {worst}{where}")


def _c3_effect() -> Claim:
    base = build_case("empty", C_LOW, 0)
    v = [_vc(base, c3) for c3 in (50e3, 152e3, 300e3)]
    return Claim("Reducing C3 destabilizes (empty, low damping)", v[0] < v[1] < v[2],
                 f"V_crit at C3 = 50/152/300 kN/rad = {_fmt(v)} km/h")


def _axle_claim(name, damping, sign_text, expect_increase) -> Claim:
    base = build_case("empty", damping, 0)
    v = _sweep(base, name, ("-20%", "0%", "20%"), 300e3)
    holds = (v[2] > v[0]) if expect_increase else (v[2] < v[0])
    d = "low" if damping == C_LOW else "high"
    return Claim(f"At high C3 {sign_text} {name} destabilizes (empty, {d} damping)", holds,
                 f"V_crit at C3 = 300 kN/rad for {name} -20/0/+20 % = {_fmt(v)} km/h")


def _c_low_scarce() -> Claim:
    v = _sweep(build_case("full", 0, 0), "c", ("0", "1e4"), 300e3)
    rel = (v[1] - v[0]) / v[0]
    return Claim("At high C3, c in the low range (0-1e4) is scarcely influential, full load "
                 "(criterion: V_crit changes < 15 %)", rel < 0.15,
                 f"V_crit at C3 = 300 kN/rad, c = 0/1e4: {_fmt(v)} km/h ({100 * rel:+.1f} %)")


def _c_saturation() -> Claim:
    v = _sweep(build_case("empty", 0, 0), "c", ("0", "2e4", "8e4", "1e5"))
    return Claim("Increasing c saturates (empty, C3 = 152): the gain from 8e4 to 1e5 is smaller "
                 "than from 0 to 2e4", (v[3] - v[2]) < (v[1] - v[0]),
                 f"V_crit at c = 0/2e4/8e4/1e5: {_fmt(v)} km/h")


def _c_sensitivity() -> Claim:
    spans = []
    for c in (C_LOW, C_HIGH):
        v = [_vc(build_case("empty", c, 0), c3) for c3 in (100e3, 200e3)]
        spans.append(v[1] - v[0])
    return Claim("High c enhances the sensitivity of the threshold to C3 (empty)",
                 spans[1] > spans[0],
                 f"V_crit(C3 = 200) - V_crit(C3 = 100): {spans[0]:.1f} km/h (c = 1e4), "
                 f"{spans[1]:.1f} km/h (c = 1e5)")


def _worst_load() -> Claim:
    loads = ("empty", "full", "front_empty_trailer_full", "front_full_trailer_empty")
    v = [_vc(build_case(load, C_HIGH, 0)) for load in loads]
    return Claim("The worst mass distribution is front empty + trailer full (high damping, "
                 "C3 = 152)", int(np.argmin(v)) == 2,
                 "V_crit " + ", ".join(f"{l} {x:.1f}" for l, x in zip(loads, v)) + " km/h")


def _first_threshold(case: MapCase, c3: float, kind: int) -> float:
    """Lowest speed [km/h] where stability is lost through a threshold of ``kind``."""
    th = thresholds(case, np.linspace(1, V_MAX, 1200), np.array([c3]))
    sel = (th.kind == kind) & th.loses_stability
    return float(th.v_kmh[sel].min()) if sel.any() else V_MAX


def _b_r_claims() -> list[Claim]:
    out = []
    for c, c3 in ((C_LOW, 300e3), (C_HIGH, 152e3)):
        base = build_case("empty", c, 0)
        v = [_first_threshold(apply_value(base, "b_R_frac", f), c3, HOPF)
             for f in ("0%", "6%", "12%")]
        out.append(Claim(f"Increasing b_R is strongly stabilizing for the Hopf threshold "
                         f"(empty, c = {c:.0e}; criterion: +12 % of l_R raises it > 20 %)",
                         v[2] > 1.2 * v[0],
                         f"Hopf threshold at C3 = {c3 / 1e3:g} kN/rad for b_R = 0/6/12 % l_R: {_fmt(v)} km/h"))
    base = build_case("empty", C_HIGH, 0)
    v = [_first_threshold(apply_value(base, "b_R_frac", f), 152e3, DIVERGENCE)
         for f in ("0%", "9%", "12%")]
    out.append(Claim("b_R > 0 brings a divergence threshold whose speed falls as b_R grows "
                     "(empty, high damping, C3 = 152 kN/rad; Fig. 10)",
                     v[0] >= V_MAX and v[2] < v[1] < V_MAX,
                     f"divergence threshold for b_R = 0/9/12 % l_R: {_fmt(v)} km/h"))
    return out


def _l_r_claim() -> Claim:
    v = _sweep(build_case("empty", C_LOW, 0), "l_R_keep_b0", ("-10%", "0%", "10%"))
    return Claim("Increasing l_R (b_R = 0) is stabilizing but scarcely influential (empty, low "
                 "damping; criterion: < 20 % change for +-10 %)",
                 v[0] < v[1] < v[2] and (v[2] - v[0]) / v[1] < 0.2,
                 f"V_crit for l_R -10/0/+10 %: {_fmt(v)} km/h")


def _mass_claims() -> list[Claim]:
    v_all = _sweep(build_case("full", C_LOW, 0), "mass_scale", ("-10%", "0%", "10%"))
    rel = abs(v_all[2] - v_all[0]) / v_all[1]
    v_tr = _sweep(build_case("front_empty_trailer_full", C_HIGH, 0), "trailer_mass_scale",
                  ("-10%", "0%", "10%"))
    v_fr = _sweep(build_case("front_full_trailer_empty", C_HIGH, 0), "front_mass_scale",
                  ("-10%", "0%", "10%"))
    return [
        Claim("Scaling all masses and inertias alike has minor effects (full, low damping; "
              "criterion: < 10 % for +-10 %)", rel < 0.10,
              f"V_crit for -10/0/+10 %: {_fmt(v_all)} km/h"),
        Claim("Increasing the trailer mass destabilizes (Fig. 14a)", v_tr[2] < v_tr[0],
              f"V_crit for trailer -10/0/+10 %: {_fmt(v_tr)} km/h"),
        Claim("Increasing the front mass stabilizes (Fig. 14b)", v_fr[2] > v_fr[0],
              f"V_crit for front -10/0/+10 %: {_fmt(v_fr)} km/h"),
    ]


def _k_claims() -> list[Claim]:
    base = build_case("empty", C_LOW, 0)
    kinds_k = {}
    for k in ("0", "4e4", "1e6"):
        kinds = classify_grid(apply_value(base, "k", k), np.linspace(1, 150, 300),
                              np.linspace(50e3, 300e3, 51))
        kinds_k[k] = sorted({int(x) for x in np.unique(kinds)} - {STABLE})
    v_low = [_vc(apply_value(base, "k", k), 60e3) for k in ("2.5e5", "1e6")]
    return [
        Claim("k = 0 gives only Hopf thresholds; k > 0 adds divergence branches (angular point)",
              kinds_k["0"] == [1] and 2 in kinds_k["4e4"],
              f"instability kinds (1 Hopf, 2 divergence): k=0 {kinds_k['0']}, "
              f"k=4e4 {kinds_k['4e4']}, k=1e6 {kinds_k['1e6']}"),
        Claim("High k broadens the instability in the lower part of the map (C3 = 60 kN/rad)",
              v_low[1] < v_low[0], f"V_crit at C3 = 60 kN/rad for k = 2.5e5/1e6: {_fmt(v_low)} km/h"),
    ]


def _damping_no_divergence_cure() -> Claim:
    case = build_case("front_empty_trailer_full", 0, 0, ["k=15000 N*m/deg"])
    res = [critical_speed(apply_value(case, "c", c)) for c in ("0", "1e5")]
    same = res[0].kind == res[1].kind == "divergence" and \
        abs(res[0].v_crit_kmh - res[1].v_crit_kmh) < 0.01
    return Claim("Damping cannot prevent divergence (a0 does not depend on c); Fig. 19 case",
                 same, f"V_crit c = 0: {res[0].v_crit_kmh:.2f} km/h ({res[0].kind}), "
                 f"c = 1e5: {res[1].v_crit_kmh:.2f} km/h ({res[1].kind})")


MANOEUVRES = (
    ("Fig. 17: empty, 40 km/h, c = k = 0 (paper: oscillating instability)", "empty", 40.0, "0", "0"),
    ("Fig. 18: full, 50 km/h, c = k = 0 (paper: divergence instability)", "full", 50.0, "0", "0"),
    ("Fig. 19: front empty + trailer full, 80 km/h, c = 0, k = 15000 N m/deg (paper: divergence)",
     "front_empty_trailer_full", 80.0, "0", "15000 N*m/deg"),
)


def manoeuvre_verdict(load: str, v_kmh: float, c, k) -> tuple[str, np.ndarray]:
    """'stable', 'oscillatory' or 'divergent' from the least-stable eigenvalue."""
    ev = eigenvalues(build_case(load, c, k), v_kmh)
    lead = ev[0]
    if lead.real < 0:
        return "stable", ev
    return ("oscillatory" if abs(lead.imag) > 1e-9 else "divergent"), ev


def _manoeuvre_claims() -> list[Claim]:
    out = []
    expected = ("oscillatory", "divergent", "divergent")
    for (text, load, v, c, k), want in zip(MANOEUVRES, expected):
        verdict, ev = manoeuvre_verdict(load, v, c, k)
        lead = ev[0]
        out.append(Claim(text, verdict == want,
                         f"linear model: {verdict}, least-stable eigenvalue {lead.real:+.4f} "
                         f"{lead.imag:+.4f}j 1/s ({abs(lead.imag) / 2 / np.pi:.3f} Hz)"))
    return out


def evaluate_claims() -> list[Claim]:
    """All claims with verdicts and the numbers behind them."""
    return [
        _speed_monotone(), _c3_effect(),
        _axle_claim("C1", C_LOW, "a reduction of", True),
        _axle_claim("C1", C_HIGH, "a reduction of", True),
        _axle_claim("C2", C_LOW, "an increase of", False),
        _axle_claim("C2", C_HIGH, "an increase of", False),
        _c_low_scarce(), _c_saturation(), _c_sensitivity(), _worst_load(),
        *_b_r_claims(), _l_r_claim(), *_mass_claims(), *_k_claims(),
        _damping_no_divergence_cure(), *_manoeuvre_claims(),
    ]


def format_claims(claims) -> str:
    lines = ["Paper claims (section 3.2, Figs. 17-19) checked with the corrected linear model",
             "(low damping c = 1e4, high c = 1e5 N m s/rad; V_crit = lowest speed of lost "
             f"stability up to {V_MAX:g} km/h)", ""]
    for i, cl in enumerate(claims, 1):
        lines.append(f"{i:2d}. [{'yes' if cl.holds else 'CONTRADICTED'}] {cl.text}")
        lines.append(f"      {cl.numbers}")
    n_yes = sum(c.holds for c in claims)
    lines.append("")
    lines.append(f"{n_yes} of {len(claims)} claims supported, {len(claims) - n_yes} contradicted")
    return "\n".join(lines)
