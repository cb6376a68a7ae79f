"""The comparison report: overlays of θ(t), table cells, agreement and reduction verdicts.

Rendering only: :mod:`cosim.studies.compare` runs the cases and passes the rows here.
"""
from __future__ import annotations

from pathlib import Path

from ...bus.scenario import verdict_start_s
from ...bus.scenario import GUST_AT_S
from ..kernel import ID_SPEED_KMH, SCHEDULE_RTOL, SWEEP_AMPS_DEG, outcome
from ...bus.plots import (fit_legends, has_value, legend_outside, mark_without_value,
                          save_figure)
from ...master import atomic_write_text, csv_row
from ..panels import Panel, draw_grid
from ..report_html import md_cell
from ...bus.metrics import GROWTH_RATE

def overlays(rows, loads, speeds, out: Path, draw=None) -> dict:
    """θ(t) per load: one panel per speed (rows) and design (columns), each with its own
    y-scale, so that a slow growth is not flattened by a large response next to it; the
    same series in ``overlay_<load>.csv``. ``draw(fn, what)``: where each figure is drawn
    (:class:`cosim.studies.aside.Aside`; default: here, now). load -> the PNG's name."""
    figures = {}
    for load in loads:
        name = f"overlay_{load}.png"
        (draw or _now)(lambda load=load, name=name: _overlay_png(rows, load, speeds,
                                                                 out / name), name)
        figures[load] = name
        _overlay_csv([r for r in rows if r["load"] == load and "_trace" in r],
                     out / f"overlay_{load}.csv")
    return figures


def _now(fn, what: str) -> None:
    fn()


def _overlay_png(rows, load: str, speeds, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    designs = list(dict.fromkeys(r["design"] for r in rows))
    grid = []
    for v in speeds:
        grid.append([])
        for j, d in enumerate(designs):
            r = next((r for r in rows if r["load"] == load and r["speed_kmh"] == float(v)
                      and r["design"] == d and "_trace" in r), None)
            title = f"{d}, {v:g} km/h" + (f": {_word(r)}" if r else "")
            grid[-1].append(Panel(title, *r["_trace"], color=f"C{j}") if r else
                            Panel(title))
    fig = plt.figure(figsize=(2.6 * len(designs) + 1, 1.9 * len(speeds) + 0.8), dpi=90)
    draw_grid(fig, grid, "time [s]", "θ [deg]",
              f"gust response θ(t), load {load} (each panel its own θ scale)")
    save_figure(fig, path, tight=False)
    plt.close(fig)


def _overlay_csv(mine, path: Path) -> None:
    """time_s (of the first series) and each series' θ [deg]; a shorter series (a run that
    stopped) leaves its cells empty."""
    lines = [csv_row(["time_s"] + [f"{r['design']}@{r['speed_kmh']:g}kmh.theta_deg"
                                   for r in mine]).rstrip("\n")]
    if mine:
        cols = [[f"{t:.6g}" for t in mine[0]["_trace"][0]]]
        cols += [[f"{x:.8g}" for x in r["_trace"][1]] for r in mine]
        n = len(cols[0])
        cols = [c[:n] + [""] * (n - len(c)) for c in cols]
        lines += [",".join(cells) for cells in zip(*cols)]
    atomic_write_text(path, "\n".join(lines) + "\n")


def growth_plot(rows, joints, loads, out: Path, draw=None) -> str:
    """σ over speed per design (one panel per load), V_crit of the map marked (``draw``: as
    for :func:`overlays`); the PNG's name."""
    (draw or _now)(lambda: _growth_png(rows, joints, loads, out / "growth_rate.png"),
                   "growth_rate.png")
    return "growth_rate.png"


def _growth_png(rows, joints, loads, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(loads), figsize=(4.2 * len(loads), 3.6), dpi=90,
                             squeeze=False, sharey=True)
    for ax, load in zip(axes[0], loads):
        for j, joint in enumerate(joints):
            mine = sorted((r for r in rows if r["design"] == joint.name and r["load"] == load
                           and has_value(r.get(GROWTH_RATE.name))),
                          key=lambda r: r["speed_kmh"])
            if mine:
                ax.plot([r["speed_kmh"] for r in mine], [r[GROWTH_RATE.name] for r in mine],
                        "o-", color=f"C{j}", lw=1, ms=3, label=joint.name)
            vc = next((r.get("v_crit_kmh") for r in rows if r["design"] == joint.name
                       and r["load"] == load and r.get("v_crit_kmh") is not None), None)
            if vc is not None:
                ax.axvline(vc, color=f"C{j}", ls=":", lw=1)
        mark_without_value(ax, [(r["speed_kmh"], outcome(r)) for r in rows if r["load"] == load
                                and not has_value(r.get(GROWTH_RATE.name))])
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_title(f"load {load}", fontsize=9)
        ax.set_xlabel("speed [km/h]")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("growth rate σ [1/s]")
    legend_outside(axes[0, -1], title="design (dotted: V_crit of the map)", title_fontsize=7)
    # fixed margins, not tight_layout nor the tight box (each a drawing of its own, 0.1 s):
    # the labels fit in them, and the figure grows by the legend at the right
    fig.subplots_adjust(left=0.07, right=0.98, top=0.9, bottom=0.14, wspace=0.08)
    fit_legends(fig)
    save_figure(fig, path, tight=False)
    plt.close(fig)


def _cell(rows, design, load, v) -> str:
    """The case's verdict sentence for a table cell (its ``|`` escaped), with its flags: a
    step check that found the step too coarse, a joint whose torque convention is in doubt."""
    r = next((r for r in rows if r["design"] == design and r["load"] == load
              and r["speed_kmh"] == float(v)), None)
    if r is None:
        return "—"
    flags = ""
    if r.get("step_check") and not r.get("step_fine"):
        flags += " ⚠ step check: " + r["step_check"]
    if r.get("joint_check"):
        flags += " ⚠ joint check: torque convention in doubt (report's first lines)"
    return md_cell(_verdict_text(r) + flags)


def _verdict_text(r: dict) -> str:
    result = outcome(r)
    if result == "failed":
        return f"failed ({r.get('error') or r.get('status')})"
    if result == "undetermined":
        return "undetermined (" + (r.get("verdict_reason") or (
            f"θ after {verdict_start_s(GUST_AT_S):g} s cannot decide: use a longer --stop-time"))\
            + ")"
    sigma = r.get(GROWTH_RATE.name)
    grew = f", grew at σ = {sigma:+.3f} 1/s" if sigma is not None and sigma == sigma else ""
    if result == "jackknifed":
        at = r.get("failed_at_s")
        return "**jackknifed**" + (f" at t = {at:.1f} s" if at is not None else "") + \
            f" (|θ| beyond the vehicle's limit{grew})"
    stopped = ""
    if r.get("status") != "ok":          # an unstable run that ended the model's validity
        why = r.get("error") or ""
        why = why.rsplit("failed: ", 1)[-1] if "failed: " in why else why
        stopped = f"; run stopped at {r['failed_at_s']:.1f} s: {why[:100]}"
    near = ", marginal" if r.get("marginal") else ""
    if r["verdict"] == "stable" and not stopped:
        how = "" if r.get("mode") != "non-oscillatory" else " (non-oscillatory)"
        return f"stable{how}{near}, " + (f"settles (5 %) in {r['settling_time_s']:.1f} s"
                                         if r["settling_time_s"] is not None else
                                         f"decays, σ = {r[GROWTH_RATE.name]:+.3f} 1/s")
    mode = r.get("mode") or "oscillatory"
    freq = f", f = {r['frequency_hz']:.3f} Hz" if r.get("frequency_hz") else ""
    return (f"**unstable** ({mode}{near}, σ = {r[GROWTH_RATE.name]:+.3f} 1/s{freq}"
            f"{stopped})")


def coupled_section(joints, loads, speeds) -> list[str]:
    """Coupled vs (c, k)-reduced least-stable eigenvalue for designs that are ours (the
    report's section; it needs no case: computed beside them)."""
    from joint_model import shipped_designs
    from vehicle_model.params import load_case

    from ...analysis.coupled import compare
    ours = [(j, j.name.removeprefix("joint_")) for j in joints
            if j.name.removeprefix("joint_") in shipped_designs()]
    if not ours:
        return []
    lines = ["## Coupled linearization vs the (c, k) reduction", "",
             "Vehicle and the joint's internal states linearized together (our designs' Python "
             "models, seal friction off) against the 4-state model with c, k from the closed-form "
             "K(jω) at the critical-mode frequency. Least-stable eigenvalues [1/s]:", "",
             "| design | load | speed | coupled | reduced | Δσ | reduction |",
             "|---|---|---|---|---|---|---|"]
    poor = []
    for j, design in ours:
        for load in loads:
            for v in speeds:
                r = compare(design, load_case(load), float(v))
                lc, lr = r.lead_coupled, r.lead_reduced
                verdict = _reduction_verdict(lc, lr)
                if verdict != "adequate":
                    poor.append(f"{j.name} {load} {v:g} km/h")
                lines.append(f"| {j.name} | {load} | {v:g} km/h | {lc.real:+.4f} {lc.imag:+.3f}j | "
                             f"{lr.real:+.4f} {lr.imag:+.3f}j | {lc.real - lr.real:+.1e} | "
                             f"{verdict} |")
    lines += ["", "The reduction is *adequate* when the coupled mode has the reduced one's kind "
              "(oscillatory/real) and |Δσ| ≤ max(1e-3 1/s, 10 % of |σ|). "
              + (f"It is not at: {'; '.join(poor)}. There the slow internal modes of the joint "
                 "(accumulator gas, bleeds and leakage, time constants of minutes) couple with "
                 "a slow vehicle root (the divergence near its threshold): the frequency-domain "
                 "c, k of the critical oscillatory mode does not represent the joint at those "
                 "near-zero frequencies, so trust the co-simulation (and its duration) there."
                 if poor else "It is everywhere in this table: the joint's internal dynamics "
                 "(oil compliance, accumulators) act far from the critical mode's frequency."), ""]
    return lines


def _agreement(rows, design: str, params) -> str:
    """One sentence: do the map (equivalent c, k) and the gust co-simulations agree?"""
    agree, differ = 0, []
    for r in rows:
        if (r["design"] != design or r.get("v_crit_kmh", 0) is None
                or outcome(r) in ("failed", "undetermined")):
            continue
        map_stable = r.get("kind") == "none" or r["speed_kmh"] < r["v_crit_kmh"]
        sim_stable = outcome(r) == "stable"
        if map_stable == sim_stable:
            agree += 1
        else:
            near = r.get("v_crit_kmh") is not None and abs(r["speed_kmh"] - r["v_crit_kmh"]) < 3
            differ.append(f"{r['load']} {r['speed_kmh']:g} km/h (map: "
                          f"{'stable' if map_stable else 'unstable'}, co-simulation: "
                          f"{'stable' if sim_stable else 'unstable'}"
                          + (", within 3 km/h of V_crit" if near else "") + ")")
    given = ", ".join(p.replace("=", " = ", 1) for p in params) if params else \
        "none (FMU start values)"
    id_error = next((r["id_error"] for r in rows if r["design"] == design and r.get("id_error")), "")
    text = f"Parameters set: {given}. " + (f"Identification of c, k FAILED: {id_error}. "
                                            if id_error else "")
    if not agree + len(differ):
        return text + "No case where both the map and a co-simulation verdict exist."
    text += (f"Map (V_crit with the equivalent c, k) and gust co-simulations agree on "
             f"stable/unstable in {agree} of {agree + len(differ)} cases")
    return text + (f"; they differ at {'; '.join(differ)}." if differ else ".")


def _amplitude_section(joints, idents, load: str) -> list[str]:
    """c, k against the amplitude at the critical-mode frequency, with what it means."""
    lines = ["## Amplitude dependence", "",
             f"c and k identified at {ID_SPEED_KMH:g} km/h and the critical-mode frequency of "
             f"load {load}, at growing amplitude θa (ratios to the 0.1° values):", "",
             "| design | " + " | ".join(f"θa = {a:g}°: c, k" for a in (0.1,) + SWEEP_AMPS_DEG)
             + " |", "|---|" + "---|" * (1 + len(SWEEP_AMPS_DEG))]
    for j, ident in zip(joints, idents):
        if ident.get("status", "ok") != "ok" or not ident.get("amplitude"):
            continue
        (_, c0, k0), *rest = ident["amplitude"]
        cells = [f"{c0:.3g}, {k0:.3g}"]
        for _, c, k in rest:        # ratios only where the 0.1° value is not ~0
            cells.append(f"{c:.3g}" + (f" ({c / c0:.2f}×)" if abs(c0) > 1.0 else "")
                         + f", {k:.3g}" + (f" ({k / k0:.2f}×)" if abs(k0) > 1e3 else ""))
        lines.append(f"| {j.name} | " + " | ".join(cells) + " |")
    lines += ["", "Reading it: seal friction (Coulomb) acts like a damping that falls as 1/rate "
              "amplitude, so c at 0.1° contains a friction share that vanishes at larger "
              "motions (mode-1 designs: c falls with θa); the accumulator gas stiffens with the "
              "stroke (k rises by a few per cent); once the relief valves cap the pressure "
              "difference the torque saturates: k falls and the hysteresis loop shows up as a "
              "large c at low frequency (stiff designs, Bhi from ≈1.5°); a shuttle that engages "
              "halves the oil series spring. The stability maps use the 0.1° values: they "
              "answer whether a small disturbance grows; how far it grows is the "
              "co-simulations' business.", ""]
    return lines


def _reduction_verdict(coupled: complex, reduced: complex) -> str:
    same_kind = (abs(coupled.imag) > 1e-6) == (abs(reduced.imag) > 1e-6)
    close = abs(coupled.real - reduced.real) <= max(1e-3, 0.1 * abs(reduced.real))
    if same_kind and close:
        return "adequate"
    return "**differs**" + ("" if same_kind else " (kind)")


def _value_range(rows, key: str) -> str:
    """'1.23e+04', or 'a … b (30–80 km/h)' for speed-scheduled rows."""
    values = [r[key] for r in rows if r.get(key) is not None]
    if not values:
        return "—"
    if not rows[0].get("scheduled"):
        return f"{values[0]:.4g}"
    speeds = [r["speed_kmh"] for r in rows]
    return f"{values[0]:.4g} … {values[-1]:.4g} ({min(speeds):g}–{max(speeds):g} km/h)"


def _word(r: dict) -> str:
    """The case's outcome word, 'marginal' added where |σ| is near zero (the same cut as run)."""
    word = outcome(r)
    return word + (" (marginal)" if r.get("marginal") and word in ("stable", "unstable")
                   else "")


def _mark(rows, design: str, load: str, v) -> str:
    r = next((r for r in rows if r["design"] == design and r["load"] == load
              and r["speed_kmh"] == float(v)), None)
    word = _word(r) if r else ""
    return word if word.startswith("stable") else f"**{word}**" if word.startswith(
        ("unstable", "jackknifed")) else "?"


def _summary(rows, joints, loads, key_speeds) -> list[str]:
    """At a glance: V_crit per design × load and the co-simulation verdict at the key speeds."""
    lines = ["## Summary", "", "V_crit from the map with the identified c, k; then the gust "
             "co-simulation at " + ", ".join(f"{v:g}" for v in key_speeds) + " km/h "
             "(? = no verdict, see the design's section).", "",
             "| design | " + " | ".join(loads) + " |", "|---|" + "---|" * len(loads)]
    for j in joints:
        cells = []
        for load in loads:
            r = next((r for r in rows if r["design"] == j.name and r["load"] == load), {})
            vc = ("none ≤ 300 km/h" if r.get("kind") == "none" else "—"
                  if r.get("v_crit_kmh") is None else f"{r['v_crit_kmh']:.1f} km/h {r['kind']}")
            cells.append(vc + ": " + " / ".join(_mark(rows, j.name, load, v) for v in key_speeds))
        flagged = any(r.get("joint_check") for r in rows if r["design"] == j.name)
        lines.append(f"| {j.name}" + (" ⚠ check the joint map (first lines)" if flagged else "")
                     + " | " + " | ".join(cells) + " |")
    return lines + [""]


def report(rows, joints, loads, speeds, figures, path, idents=(), coupled=None) -> None:
    """report.md (``coupled``: :func:`coupled_section`'s lines if made before)."""
    lines = ["# Joint comparison", "",
             f"Gust 1000 N on the trailer for 0.2 s at {GUST_AT_S:g} s; verdicts from θ(t) after "
             f"{verdict_start_s(GUST_AT_S):g} s (growth rate σ of the dominant mode). Equivalent c, k identified "
             f"through the FMU at {ID_SPEED_KMH:g} km/h, 0.1°, at the frequency of each load's "
             "critical mode; V_crit from the linear model with them. A joint whose c or k "
             f"changes by more than {SCHEDULE_RTOL:.0%} of |K(jω)| up to the highest speed is "
             "speed-scheduled: it is identified at every speed (the range is shown) and V_crit "
             "uses c(V), k(V) interpolated between the speeds.", ""]
    key_speeds = list(speeds)                   # every requested speed
    lines += _summary(rows, joints, loads, key_speeds)
    for j in joints:
        lines += [f"## {j.name}", "", "| load | c_eq [N m s/rad] | k_eq [N m/rad] | V_crit (map) | "
                  + " | ".join(f"{v:g} km/h" for v in key_speeds) + " |",
                  "|---|---|---|---|" + "---|" * len(key_speeds)]
        for load in loads:
            mine = [r for r in rows if r["design"] == j.name and r["load"] == load]
            r = mine[0]
            ceq, keq = (_value_range(mine, key) for key in ("c_eq_nms_per_rad", "k_eq_nm_per_rad"))
            vc = ("stable to 300 km/h" if r.get("kind") == "none" else
                  "—" if r.get("v_crit_kmh") is None else f"{r['v_crit_kmh']:.1f} km/h ({r['kind']})")
            if r.get("scheduled"):
                vc += ", with c(V), k(V)"
            lines.append(f"| {load} | {ceq} | {keq} | {vc} | "
                         + " | ".join(_cell(rows, j.name, load, v) for v in key_speeds) + " |")
        lines += ["", _agreement(rows, j.name, j.params), ""]
    if idents:
        lines += _amplitude_section(joints, idents, loads[0])
    lines += coupled_section(joints, loads, key_speeds) if coupled is None else coupled
    growth = figures.pop("_growth", None)
    if growth:
        lines += ["## Growth rate over speed", "", "σ of θ(t) after the gust per design and load "
                  "(σ > 0: the motion grows); the vertical lines mark V_crit of the map.", "",
                  f"![growth rate]({growth})", ""]
    lines += ["## Gust responses", ""]
    for load, fig in figures.items():
        lines += [f"### {load}", "", f"![{load}]({fig})", ""]
    lines += ["All numbers: `summary.csv`; traces: `traces/`; overlays: `overlay_<load>.csv`.", ""]
    atomic_write_text(path, "\n".join(lines))


def step_check_lines(rows) -> str:
    """The report's first lines on the step check (``--step-check``): every case whose step
    is too coarse or whose verdict flips between h and h/2, or that all passed."""
    checked = [r for r in rows if r.get("step_check")]
    if not checked:
        return ""
    bad = [r for r in checked if not r.get("step_fine")]
    if not bad:
        return (f"\n**Step check:** all {len(checked)} gust cases step fine at 1 ms (every "
                "number changes by less than 1 % at 0.5 ms; `summary.csv` column "
                "`step_check`).\n")
    return "".join(f"\n**Step check:** {r['design']}, {r['load']}, {r['speed_kmh']:g} km/h: "
                   f"{r['step_check']}\n" for r in bad)
