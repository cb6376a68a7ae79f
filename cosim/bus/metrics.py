"""The numbers a run or study reports, each named once: its column/key name, unit, symbol and
what it means. Sidecars, summaries, sweep results, tune requirements, reports and plots take
the names (and units, labels) from here; the dataclass fields of the verdict carry the same
names (``Verdict.growth_rate_per_s``)."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Metric:
    """A reported number: ``name`` (the key in every file), ``unit``, ``symbol`` and a
    one-line ``description`` (with its sign convention where it has one)."""

    name: str
    unit: str
    symbol: str
    description: str

    @property
    def label(self) -> str:
        """An axis label: '<description's head> <symbol> [<unit>]'."""
        head = self.description.split(" (")[0].split(" of ")[0]
        return f"{head} {self.symbol} [{self.unit}]".replace("  ", " ")


GROWTH_RATE = Metric("growth_rate_per_s", "1/s", "σ",
                     "growth rate of the least-damped mode of the articulation after the "
                     "gust (> 0: the motion grows)")
FREQUENCY = Metric("frequency_hz", "Hz", "f", "frequency of the least-damped mode "
                   "(0: non-oscillatory)")
V_CRIT = Metric("v_crit_kmh", "km/h", "V_crit",
                "critical speed of the map from the identified c, k")
C_EQ = Metric("c_eq_nms_per_rad", "N.m.s/rad", "c_eq", "equivalent damping of the joint")
K_EQ = Metric("k_eq_nm_per_rad", "N.m/rad", "k_eq", "equivalent stiffness of the joint")
PEAK_THETA = Metric("peak_theta_deg", "deg", "θ_max",
                    "largest articulation angle after the gust")
PEAK_TORQUE = Metric("peak_torque_nm", "N.m", "M_max", "largest joint torque in the gust run")
PEAK_PRESSURE = Metric("peak_pressure_bar", "bar", "p_max",
                       "highest line pressure (absolute) in the gust run")
ENERGY = Metric("energy_dissipated_j", "J", "E", "energy the joint dissipates in the gust run")
SAFE_GUST = Metric("safe_gust_n", "N", "F_safe",
                   "largest gust the bus recovers from (post-critical)")
SETTLING = Metric("settling_time_s", "s", "t_s", "time after the gust until |θ| stays within "
                  "5 % of its peak (a stable run)")
STEP_CHANGE = Metric("step_change", "1", "Δ_h/2", "largest change of σ, f, peak θ, peak "
                     "torque of the gust run when its step is halved (1 for a flipped "
                     "verdict; docs/step-check.md)")

#: every metric by its name
METRICS = {m.name: m for m in (GROWTH_RATE, FREQUENCY, V_CRIT, C_EQ, K_EQ, PEAK_THETA,
                               PEAK_TORQUE, PEAK_PRESSURE, ENERGY, SAFE_GUST, SETTLING,
                               STEP_CHANGE)}
#: names a number had in files of earlier versions -> its name now (resumed studies)
OLD_NAMES = {"sigma_per_s": GROWTH_RATE.name, "energy_j": ENERGY.name}


def current_names(record: dict) -> dict:
    """``record`` with the numbers of an earlier version's names under their names now."""
    old = {k: v for k, v in record.items() if k in OLD_NAMES and OLD_NAMES[k] not in record}
    return {**{k: v for k, v in record.items() if k not in old},
            **{OLD_NAMES[k]: v for k, v in old.items()}}
