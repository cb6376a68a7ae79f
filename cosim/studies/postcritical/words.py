"""``report.md`` of ``buscosim postcritical``: what the diagram means for the design, in words."""
from __future__ import annotations

from ..report_html import md_cell
from ...bus.scenario import GUST_DURATION_S, GUST_FORCE_N as PAPER_GUST_N



def safe_gust_reading() -> str:
    """What a safe gust of hundreds of kN means: the basin's size, not a wind load."""
    from vehicle_model.params import load_case
    m_t = load_case("empty").m_R / 1e3
    return ("Reading the safe gust: it measures the basin of straight running, not a wind "
            f"load. A pulse of F for {GUST_DURATION_S:g} s gives the trailer an impulse of "
            f"F × {GUST_DURATION_S:g} s: 300 kN is {300 * GUST_DURATION_S:g} kN s, which would "
            f"set the empty trailer ({m_t:.3g} t) moving sideways at "
            f"{300e3 * GUST_DURATION_S / (m_t * 1e3):.2g} m/s, far beyond a side wind's push. "
            "A safe gust of hundreds of kN means the bus comes back from anything the road "
            "does to it at that speed; a few kN or less, that an everyday disturbance (a kerb, "
            "a lane change, a side wind) can start the oscillation; an unstable cycle's "
            "amplitude is the articulation beyond which it does.")


def _kn(force_n) -> str:
    return "—" if force_n is None else f"{force_n / 1000:.3g} kN"


def _hopf_lines(s: dict) -> list[str]:
    if s.get("v_crit_kmh") is None:
        return ["No Hopf point: the (c, k)-reduced model loses stability by divergence or not at "
                "all up to 300 km/h, so no limit cycle is born from straight running."]
    out = [f"Linear threshold (Routh–Hurwitz with c = {s['c_nms_per_rad']:.4g} N m s/rad, "
           f"k = {s['k_nm_per_rad']:.4g} N m/rad identified at {s['identified_at_kmh']:.4g} km/h): "
           f"**V_crit = {s['v_crit_kmh']:.2f} km/h**, a Hopf point at "
           f"{s['frequency_hz']:.3f} Hz. First Lyapunov coefficient of the nonlinear vehicle "
           f"({s['tyre']} tyres) with the joint reduced to c, k: l1 = {s['lyapunov_1']:.3g} → "
           f"**{s['kind']}**."]
    fit = s.get("amplitude_exponent")
    if fit is not None:
        out.append(f"The co-simulated cycles near V_crit lie {s['branch_side']} it (the "
                   f"co-simulated bus's Hopf point is **{s['kind_cosim']}**); amplitude ∝ "
                   f"|V − V_crit|^{fit:.2f} (theory 0.5), amplitude² reaches zero at "
                   f"{s['v_hopf_cosim_kmh']:.2f} km/h (the **amplitude² fit** over the cycles "
                   "within 3 km/h of V_crit: the co-simulated Hopf point the tables and the "
                   "diagram use). "
                   + ("This agrees with the sign of l1." if s.get("agrees_with_lyapunov")
                      else "This does **not** agree with the sign of l1 (the joint's own "
                      "nonlinearity, absent from the reduced model, decides)."))
    return out


def _meaning(study, s: dict, branches, safe) -> list[str]:
    vc = s.get("v_crit_kmh")
    below = [x for x in safe if vc is not None and x["speed_kmh"] < vc]
    lines = []
    unsafe_small = [x for x in below if x["max_safe_gust_n"] is not None
                    and x["max_safe_gust_n"] < PAPER_GUST_N]
    if below:
        worst = max(below, key=lambda x: x["speed_kmh"])
        shrinks = ("the margin shrinks to zero as the speed approaches V_crit (the unstable "
                   "cycle that bounds the basin shrinks onto straight running)"
                   if s.get("kind_cosim") == "subcritical" else
                   "no small unstable cycle bounds the basin, so the margin stays large up to "
                   "V_crit")
        lines.append(f"Below V_crit straight running is stable, but only inside a basin: at "
                     f"{worst['speed_kmh']:.4g} km/h a gust above {_kn(worst['max_safe_gust_n'])} "
                     f"at the trailer (0.2 s pulse) starts a jackknife oscillation; {shrinks}.")
        step = max(1, len(below) // 6)
        picks = below[::step] + ([worst] if below[::step][-1] is not worst else [])
        lines.append("Largest safe gust: " + ", ".join(
            ("none up to the largest tried" if x["max_safe_gust_n"] is None
             else _kn(x["max_safe_gust_n"])) + f" at {x['speed_kmh']:.4g} km/h"
            for x in picks) + ". " + safe_gust_reading())
    if unsafe_small:
        v_lo = min(x["speed_kmh"] for x in unsafe_small)
        lines.append(f"From {v_lo:.4g} km/h on (below V_crit), even the paper's 1 kN gust is "
                     "enough.")
    stable = [b for b in branches if b["stable"]]
    if stable:
        b = max(stable, key=lambda b: b["speed_kmh"])
        lines.append(f"Stable limit cycles exist: at {b['speed_kmh']:.4g} km/h the bus settles "
                     f"into a bounded oscillation of ±{b['amplitude_deg']:.3g}° "
                     f"(period {b['period_s']:.3g} s) instead of straight running.")
    for f in s.get("folds") or []:
        a, b = f["bracket_kmh"]
        where = (f"at {f['v_fold_kmh']:.2f} km/h (± {(b - a) / 2:.2g} km/h)"
                 if f.get("v_fold_kmh") is not None else f"between {a:.4g} and {b:.4g} km/h")
        lines.append(f"Two cycles meet and vanish (a fold) {where}: beyond it the bounded "
                     "oscillation is lost and the bus jackknifes.")
    if not s.get("restores_state", True):
        lines.append("The joint FMU cannot get and set its state: every kick restarted the "
                     "co-simulation from straight running (slower, the same orbits).")
    if vc is not None and not any(b["speed_kmh"] > vc for b in branches):
        lines.append(f"Above V_crit no bounded periodic motion with |θ| below "
                     f"{s['escape_deg']:.0f}° exists: any disturbance grows until the "
                     "jackknife limit.")
    return lines


def _step_lines(s: dict) -> list[str]:
    """The step check's verdicts first (``--step-check``): one line per checked speed."""
    checks = s.get("step_check") or []
    if not checks:
        return []
    lines = [f"**Step check:** {c['sentence']}" for c in checks]
    hp = s.get("step_check_hopf")
    if hp:
        lines.append(f"**Step check:** the *amplitude² fit over the step-checked speeds "
                     f"only* (within 0.3 km/h of V_crit; a separate estimate from the "
                     f"amplitude² fit the tables use) is at {hp['v_hopf_cosim_kmh']:.4f} km/h at "
                     f"1 ms and "
                     f"{hp['v_hopf_cosim_half_kmh']:.4f} km/h at 0.5 ms "
                     f"({hp['change_kmh']:+.4f} km/h); extrapolated to h -> 0 "
                     f"{hp['extrapolated_kmh']:.4f} km/h (V_crit of the linear model "
                     f"{hp['v_crit_kmh']:.4f} km/h)")
    return lines + [""]


def report_lines(study, s: dict, branches, safe) -> list[str]:
    lines = [f"# Post-critical analysis: {study.joint.name}, load {study.load}, "
             f"{study.tyre} tyres" + (f" (μ = {study.mu:g})" if study.tyre == "magic" else ""),
             "", *_step_lines(s), *_hopf_lines(s), "", "## What it means", "",
             *(f"- {x}" for x in _meaning(study, s, branches, safe)), "",
             "![bifurcation diagram](bifurcation.png)",
             "", "## Safe gust and cycles per speed", "",
             "| speed [km/h] | largest safe gust | cycles: amplitude [°], period [s], "
             "multiplier, stable |", "|---|---|---|"]
    by_v: dict = {}
    for b in branches:
        by_v.setdefault(b["speed_kmh"], []).append(b)
    for x in safe:
        cyc = "; ".join(f"{b['amplitude_deg']:.3g}°, {b['period_s']:.4g} s, "
                        f"{b['floquet_max']:.4g}, {'yes' if b['stable'] else 'no'}"
                        for b in by_v.get(x["speed_kmh"], [])) or "none"
        g = x["max_safe_gust_n"]
        cell = "none up to 1.5 MN" if g is None else _kn(g)
        lines.append(f"| {x['speed_kmh']:.4g} | {md_cell(cell)} | {md_cell(cyc)} |")
    if s.get("failed_speeds"):
        lines += ["", "Speeds that FAILED: " + "; ".join(f"{v:.4g} km/h: {e}"
                                                        for v, e in s["failed_speeds"])]
    lines += ["", "## Method and assumptions", "",
              "Straight running at a held speed. Periodic orbits of the co-simulated bus (the "
              "FMUs, their coupling and step as in `buscosim run`) by shooting on the section "
              "θ = 0 (θ' > 0): a gust pulse from the saved straight running, then the return "
              "map of the cycle amplitude max|θ| between crossings; an orbit is a fixed point "
              "of the map, its multiplier the map's slope (> 1: unstable). The map is "
              "one-dimensional because the other modes are damped within a period. Motions "
              f"beyond {s['escape_deg']:.0f}° count as escaped (jackknife limit 60°). The safe "
              "gust is bisected to 1 % on 8 cycles after the gust. l1 uses the joint's equivalent "
              "c, k, so it misses the joint's own nonlinearity (friction, relief valves); "
              "the co-simulated branch includes it."]
    return lines
