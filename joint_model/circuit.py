"""The hydraulic circuit of a design, compiled for fast scalar evaluation (../shared/specs/joint.md §5–6).

State vector x (list of floats)::

    x[0], x[1]            p_X, p_Y  line pressures [Pa abs]
    x[2 : 2 + n_acc]      gas volume of each accumulator [m^3]
    x[-1]                 valve conductance G [m^3/(s Pa)] (design C only)

Sign convention: the torque M is the reaction torque that *resists* θ > 0 and
s > 0 (linearization M ≈ c s + k θ); the vehicle's θ equation uses −M.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from . import components as comp
from .design import BAR, Design, value
from .geometry import kinematics

P_ATM = comp.P_ATM_PA
REF_TEMPERATURE_K = 313.15   # laminar conductances in the design files are at 40 °C


@dataclass(frozen=True)
class Settings:
    """Run-time settings that override a design (FMU parameters).

    Parameters
    ----------
    temperature_c : float or None
        Oil temperature [°C]; None keeps the design's.
    friction_scale : float
        Factor on the seal friction (0 switches it off, as the identification
        recipe of the spec wants).
    k_mech_nm_per_rad : float or None
        Mechanical centring spring; None keeps the design's.
    """

    temperature_c: float | None = None
    friction_scale: float = 1.0
    k_mech_nm_per_rad: float | None = None


class Outputs(NamedTuple):
    torque_nm: float
    p_x_pa: float
    p_y_pa: float
    power_dissipated_w: float


class Circuit:
    """Compiled circuit: component tables with indices, SI values and derived conductances."""

    def __init__(self, design: Design, settings: Settings = Settings()):
        self.design = design
        self.geometry = g = design.geometry
        t_c = design.temperature_c if settings.temperature_c is None else settings.temperature_c
        self.temperature_k = t_c + 273.15
        self.rho = comp.oil_density(self.temperature_k)
        self.visc_scale = (comp.oil_dynamic_viscosity(REF_TEMPERATURE_K)
                           / comp.oil_dynamic_viscosity(self.temperature_k))
        self.p_charge = P_ATM + design.charge_pressure_bar * BAR
        k0 = kinematics(g, 0.0)
        self.d0 = k0.d_x
        self.v_line0 = k0.v_x
        fl = design.fluid
        self.air = (value("fluid", fl, "air_fraction"), value("fluid", fl, "air_polytropic_index"),
                    value("fluid", fl, "hose_bulk_modulus_pa"))
        self.hose_fraction = g.hose_volume_m3 / k0.v_x
        idx = {n: i for i, n in enumerate(design.nodes)}
        self.node_index = idx
        self.acc = [(a["precharge_volume_l"] * 1e-3, P_ATM + a["precharge_pressure_bar"] * BAR,
                     P_ATM + a.get("charge_pressure_bar", design.charge_pressure_bar) * BAR,
                     value("accumulator", a, "polytropic_index")) for a in design.accumulators]
        self.n_acc = len(self.acc)
        self._compile_branches(design, idx)
        f = design.friction
        sc = settings.friction_scale
        self.friction = (sc * value("friction", f, "preload_n"), sc * value("friction", f, "pressure_coeff_n_per_pa"),
                         sc * value("friction", f, "viscous_ns_per_m"), value("friction", f, "coulomb_velocity_mps"))
        es = design.end_stop
        self.stop = (g.theta_stop_rad, value("end_stop", es, "stiffness_nm_per_rad"),
                     value("end_stop", es, "damping_nms_per_rad"))
        self.k_mech = (design.k_mech_nm_per_rad if settings.k_mech_nm_per_rad is None
                       else settings.k_mech_nm_per_rad)
        self.n_states = 2 + self.n_acc + (1 if self.prop else 0)
        self._kin_theta, self._kin = None, None
        self.flow_power_w = 0.0
        air, n_air, beta_hose = self.air
        self._beta_consts = (8.4e9 * math.exp(-0.0058 * self.temperature_k), air / (1.0 - air),
                             1.0 / n_air, n_air, self.hose_fraction / beta_hose)

    def _compile_branches(self, design: Design, idx: dict) -> None:
        def partners(line):
            return {lam["b"] if lam["a"] == line else lam["a"] for lam in design.laminar
                    if line in (lam["a"], lam["b"])}
        # a bleed joins a line to an accumulator that the other line also reaches (common
        # accumulator); a node reached from one line only is that line's private accumulator
        common = (partners("X") & partners("Y")) - {"X", "Y"}
        self.private_nodes = {line: sorted(partners(line) - common - {"X", "Y"})
                              for line in ("X", "Y")}
        bleed = sum(lam.get("conductance_m3_per_s_pa", 0.0) for lam in design.laminar
                    if {lam["a"], lam["b"]} & {"X"} and {lam["a"], lam["b"]} & common)
        self.bleed_per_line = bleed * self.visc_scale
        self.laminar = []
        for lam in design.laminar:
            if "damping_nms_per_rad" in lam:
                # G0 = D0²/c − G_b/2 so that the small-signal damping is c (../shared/specs/joint.md §5, DER)
                g0 = self.d0 ** 2 / lam["damping_nms_per_rad"] - bleed / 2
            else:
                g0 = lam["conductance_m3_per_s_pa"]
            sched = (value("laminar", lam, "angle_gain_max"), math.radians(value("laminar", lam, "angle_gain_from_deg")),
                     math.radians(value("laminar", lam, "angle_gain_to_deg")))
            self.laminar.append((idx[lam["a"]], idx[lam["b"]], g0 * self.visc_scale, sched))
        self.relief = [(idx[r["a"]], idx[r["b"]], r["crack_bar"] * BAR, r["full_bar"] * BAR,
                        r["area_mm2"] * 1e-6, bool(value("relief", r, "two_way"))) for r in design.relief]
        self.check = [(idx[c["a"]], idx[c["b"]], c["crack_bar"] * BAR, c["full_bar"] * BAR,
                       c["area_mm2"] * 1e-6) for c in design.check]
        sh = design.shuttle
        self.shuttle = None if sh is None else (
            idx[sh["supply"]], sh["conductance_m3_per_s_pa"], value("shuttle", sh, "override_bar") * BAR,
            value("shuttle", sh, "full_bar") * BAR)
        pv = design.proportional_valve
        self.prop = None if pv is None else (
            idx[pv["a"]], idx[pv["b"]], pv["c_low_nms_per_rad"], pv["c_high_nms_per_rad"],
            pv["v_low_kmh"], pv["v_high_kmh"], value("proportional_valve", pv, "angle_gain_max"),
            math.radians(value("proportional_valve", pv, "angle_gain_from_deg")),
            math.radians(value("proportional_valve", pv, "angle_gain_to_deg")), pv["time_constant_s"])

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _gain(sched, theta: float) -> float:
        g_max, th1, th2 = sched
        if g_max == 1.0:
            return 1.0
        return 1.0 + (g_max - 1.0) * comp.smoothstep((abs(theta) - th1) / (th2 - th1))

    def valve_command(self, theta: float, speed_mps: float) -> float:
        """Commanded conductance G_cmd of the proportional valve (design C)."""
        _, _, c_lo, c_hi, v1, v2, g_max, th1, th2, _ = self.prop
        v_kmh = speed_mps * 3.6
        c_cmd = (c_lo + (c_hi - c_lo) * comp.smoothstep((v_kmh - v1) / (v2 - v1))) \
            * self._gain((g_max, th1, th2), theta)
        return max(self.d0 ** 2 / c_cmd - self.bleed_per_line / 2, 1e-13)

    def node_pressures(self, x) -> list:
        p = [x[0], x[1]]
        for i, (v_pre, p_pre, p_ch, n) in enumerate(self.acc):
            p.append(comp.accumulator_pressure(x[2 + i], v_pre, p_pre, p_ch, n))
        return p

    def trim_state(self, speed_mps: float = 0.0, theta0: float = 0.0) -> list:
        """Equilibrium at θ = s = 0, or the quasi-static preload at ``theta0`` (../shared/specs/joint.md §6)."""
        x = [self.p_charge, self.p_charge] + [comp.charged_gas_volume(*a[:3]) for a in self.acc]
        if self.prop:
            x.append(self.valve_command(0.0, speed_mps))
        if theta0:
            k0, k1 = kinematics(self.geometry, 0.0), kinematics(self.geometry, theta0)
            for line, dv in ((0, k1.v_x - k0.v_x), (1, k1.v_y - k0.v_y)):
                acc = self._private_accumulator(line)
                if acc is not None:
                    x[2 + acc] -= dv
                    x[line] = self.node_pressures(x)[2 + acc]
        return x

    def _private_accumulator(self, line: int):
        """Index of the accumulator joined by a restriction to ``line`` only, if any."""
        nodes = self.private_nodes["XY"[line]]
        return self.node_index[nodes[0]] - 2 if nodes else None

    # ------------------------------------------------------------------ right-hand side
    def _kinematics(self, theta: float):
        # Newton evaluates the rhs many times at the same θ (the sub-step end)
        if theta != self._kin_theta:
            self._kin_theta, self._kin = theta, kinematics(self.geometry, theta)
        return self._kin

    def rhs(self, x, theta: float, s: float, speed_mps: float, want_outputs: bool = False):
        """dx/dt at state ``x`` and inputs θ [rad], s [rad/s], speed [m/s].

        With ``want_outputs`` also returns :class:`Outputs` (torque, pressures, power).
        """
        kin = self._kinematics(theta)
        p = self.node_pressures(x)
        q = [0.0] * len(p)
        diss = 0.0
        for a, b, g0, sched in self.laminar:
            dp = p[a] - p[b]
            flow = g0 / self._gain(sched, theta) * dp
            q[a] -= flow
            q[b] += flow
            diss += flow * dp
        for a, b, crack, full, area, two_way in self.relief:
            dp = p[a] - p[b]
            flow = comp.relief_flow(dp, crack, full, area, self.rho, two_way)
            q[a] -= flow
            q[b] += flow
            diss += flow * dp
        for a, b, crack, full, area in self.check:
            dp = p[a] - p[b]
            flow = comp.check_flow(dp, crack, full, area, self.rho)
            q[a] -= flow
            q[b] += flow
            diss += flow * dp
        if self.shuttle:
            z, g_s, p_ov, p_full = self.shuttle
            qx, qy = comp.shuttle_flows(p[z], p[0], p[1], g_s, p_ov, p_full)
            q[z] -= qx + qy
            q[0] += qx
            q[1] += qy
            diss += qx * (p[z] - p[0]) + qy * (p[z] - p[1])
        dx = [0.0] * self.n_states
        if self.prop:
            a, b = self.prop[0], self.prop[1]
            dp = p[a] - p[b]
            flow = x[-1] * dp
            q[a] -= flow
            q[b] += flow
            diss += flow * dp
            dx[-1] = (self.valve_command(theta, speed_mps) - x[-1]) / self.prop[-1]
        k0, eps0, inv_n, n_air, hose = self._beta_consts
        for line, vol, disp in ((0, kin.v_x, kin.d_x), (1, kin.v_y, kin.d_y)):
            # effective bulk modulus, inlined from components.effective_bulk_modulus
            pl = p[line] if p[line] > 2e3 else 2e3
            beta_l = k0 + 11.9 * (pl - P_ATM)
            eps = eps0 * (P_ATM / pl) ** inv_n
            beta = 1.0 / ((1.0 + eps * beta_l / (n_air * pl)) / (beta_l * (1.0 + eps)) + hose)
            dx[line] = beta / vol * (q[line] - disp * s)
        for i in range(self.n_acc):
            dx[2 + i] = -q[2 + i]
        self.flow_power_w = diss
        if not want_outputs:
            return dx
        return dx, self._outputs(kin, p, theta, s, diss)

    def _outputs(self, kin, p, theta, s, diss) -> Outputs:
        m_h = -(p[0] - P_ATM) * kin.d_x - (p[1] - P_ATM) * kin.d_y
        f_pre, f_p, b_v, v_c = self.friction
        m_f = comp.seal_friction_torque(s, kin.h_l, kin.h_r, p[0], p[1], f_pre, f_p, b_v, v_c)
        m_s, m_s_elastic = comp.end_stop_torque(theta, s, *self.stop)
        torque = m_h + m_f + m_s + self.k_mech * theta
        return Outputs(torque, p[0], p[1], diss + m_f * s + (m_s - m_s_elastic) * s)

    def outputs_after_solve(self, x, theta: float, s: float) -> Outputs:
        """Outputs at a state the implicit solver just converged to.

        The valve power is taken from the solver's last rhs evaluation (at the
        previous Newton iterate, within the Newton tolerance of ``x``), so no
        flows are computed again; the torque uses ``x`` itself.
        """
        return self._outputs(self._kinematics(theta), self.node_pressures(x), theta, s,
                             self.flow_power_w)

    def outputs(self, x, theta: float, s: float, speed_mps: float) -> Outputs:
        """Torque [N m] (resisting), line pressures [Pa abs] and dissipated power [W]."""
        return self.rhs(x, theta, s, speed_mps, want_outputs=True)[1]

    def tolerances(self) -> list:
        """Absolute Newton tolerances per state (0.01 Pa, 1e-11 m^3, 1e-17 m^3/(s Pa))."""
        return [0.01, 0.01] + [1e-11] * self.n_acc + ([1e-17] if self.prop else [])
