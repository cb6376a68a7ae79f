"""Component laws of the hydraulic joint (../shared/specs/joint.md §3–4), each a small scalar function.

Conventions: flows Q [m^3/s] go from port a to port b, Δp = p_a − p_b [Pa];
pressures are absolute unless a name says ``_gauge``. Pure Python (``math``)
because these run in the FMU's inner loop on scalars.
"""
from __future__ import annotations

import math

P_ATM_PA = 101325.0


def smoothstep(x: float) -> float:
    """C¹ step S(x) = 3x² − 2x³ on [0, 1], clamped to 0 below and 1 above."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


# ---------------------------------------------------------------- fluid
def oil_density(temperature_k: float) -> float:
    """Density of the generic ISO VG 46 oil [kg/m^3] (OpenHydraulics GenericOil)."""
    return 870.0 / (1.0 + 7.7e-4 * (temperature_k - 273.15))


def oil_kinematic_viscosity(temperature_k: float) -> float:
    """Walther law log10 log10(ν + 0.7) = 9.32 − 3.65 log10 T, ν in cSt; returns m^2/s."""
    nu_cst = 10.0 ** (10.0 ** (9.32 - 3.65 * math.log10(temperature_k))) - 0.7
    return nu_cst * 1e-6


def oil_dynamic_viscosity(temperature_k: float) -> float:
    """μ = ρ ν [Pa s]."""
    return oil_density(temperature_k) * oil_kinematic_viscosity(temperature_k)


def effective_bulk_modulus(p_pa: float, temperature_k: float, hose_fraction: float,
                           air_fraction: float = 0.002, n_air: float = 1.0,
                           beta_hose_pa: float = 0.5e9) -> float:
    """Effective bulk modulus of oil with entrained air in a compliant hose [Pa].

    ``hose_fraction`` is V_hose / V_line (the part of the line that is hose).
    β_e → 0 as p → 0 keeps pressures positive (crude cavitation model).
    """
    p = p_pa if p_pa > 2e3 else 2e3
    k0 = 8.4e9 * math.exp(-0.0058 * temperature_k)
    beta_l = k0 + 11.9 * (p - P_ATM_PA)
    eps = air_fraction / (1.0 - air_fraction) * (P_ATM_PA / p) ** (1.0 / n_air)
    beta_mix = beta_l * (1.0 + eps) / (1.0 + eps * beta_l / (n_air * p))
    return 1.0 / (1.0 / beta_mix + hose_fraction / beta_hose_pa)


# ---------------------------------------------------------------- restrictions and valves
def orifice_flow(dp: float, area_m2: float, rho: float, cd: float = 0.7,
                 p_transition_pa: float = 0.5e5) -> float:
    """Orifice Q = C_d A √(2/ρ) Δp / (Δp² + p_t²)^¼ (MSL regRoot): odd, C¹, laminar near 0."""
    if area_m2 <= 0.0:
        return 0.0
    return cd * area_m2 * math.sqrt(2.0 / rho) * dp / (dp * dp + p_transition_pa ** 2) ** 0.25


def relief_opening(dp: float, crack_pa: float, full_pa: float, two_way: bool) -> float:
    """Opening λ ∈ [0, 1] of a pressure-relief valve: S((|Δp| or Δp − p_crack)/(p_full − p_crack))."""
    x = abs(dp) if two_way else dp
    return smoothstep((x - crack_pa) / (full_pa - crack_pa))


def relief_flow(dp: float, crack_pa: float, full_pa: float, area_m2: float, rho: float,
                two_way: bool = True) -> float:
    """Flow through a relief valve; ``two_way`` is the X↔Y pair, else one-way a→b."""
    lam = relief_opening(dp, crack_pa, full_pa, two_way)
    return orifice_flow(dp, lam * area_m2, rho) if lam > 0.0 else 0.0


def check_flow(dp: float, crack_pa: float, full_pa: float, area_m2: float, rho: float) -> float:
    """Check valve a→b: opens for Δp > p_crack, fully at p_full; one-way."""
    lam = smoothstep((dp - crack_pa) / (full_pa - crack_pa))
    return orifice_flow(dp, lam * area_m2, rho) if lam > 0.0 else 0.0


def shuttle_flows(p_z: float, p_x: float, p_y: float, conductance: float,
                  p_override_pa: float = 2e5, p_full_pa: float = 3e5) -> tuple[float, float]:
    """Closed-centre low-line selector Z→{X, Y}: connects Z only to the LOW line.

    Returns (Q_Z→X, Q_Z→Y).
    """
    span = p_full_pa - p_override_pa
    w_x = smoothstep((p_y - p_x - p_override_pa) / span)
    w_y = smoothstep((p_x - p_y - p_override_pa) / span)
    return w_x * conductance * (p_z - p_x), w_y * conductance * (p_z - p_y)


# ---------------------------------------------------------------- accumulator
def accumulator_pressure(v_gas: float, v_pre: float, p_pre_abs: float, p_charge_abs: float,
                         n: float = 1.4, stop_stiffness: float = 1e12) -> float:
    """Gas pressure [Pa abs] of a bladder accumulator at gas volume ``v_gas`` [m^3].

    Charged isothermally from precharge (p_pre, V_pre) to (p_charge, V_gc), then
    polytropic p = p_charge (V_gc / V_g)^n, with penalty hard stops at the empty
    (V_g > V_pre) and full (V_g < 0.05 V_pre) ends.
    """
    v_gc = v_pre * p_pre_abs / p_charge_abs
    vg = v_gas if v_gas > 1e-3 * v_pre else 1e-3 * v_pre
    p = p_charge_abs * (v_gc / vg) ** n
    if v_gas > v_pre:
        p -= stop_stiffness * (v_gas - v_pre)
    elif v_gas < 0.05 * v_pre:
        p += stop_stiffness * (0.05 * v_pre - v_gas)
    return p


def charged_gas_volume(v_pre: float, p_pre_abs: float, p_charge_abs: float) -> float:
    """Gas volume V_gc after isothermal charging [m^3]."""
    return v_pre * p_pre_abs / p_charge_abs


# ---------------------------------------------------------------- mechanics
def seal_friction_torque(s: float, h_l: float, h_r: float, p_x: float, p_y: float,
                         f_pre_n: float, f_p: float, b_v: float, v_c: float) -> float:
    """Seal friction torque M_f = Σ F_f,i h_i, F_f = F_C tanh(l̇/v_c) + b_v l̇ [N m]."""
    f_c = f_pre_n + f_p * (p_x + p_y - 2.0 * P_ATM_PA)
    m = 0.0
    for h in (h_l, h_r):
        ldot = h * s
        f = (f_c * math.tanh(ldot / v_c) if f_c != 0.0 else 0.0) + b_v * ldot
        m += f * h
    return m


def end_stop_torque(theta: float, s: float, theta_stop: float, k_stop: float,
                    d_stop: float) -> tuple[float, float]:
    """Elasto-gap end stop: (torque [N m], its elastic part) — pushing only.

    The damping torque is limited to the spring torque (MSL ElastoGap).
    """
    pen = abs(theta) - theta_stop
    if pen <= 0.0:
        return 0.0, 0.0
    sg = 1.0 if theta > 0 else -1.0
    spring = k_stop * pen
    damp = d_stop * s * sg
    damp = max(-spring, min(spring, damp))
    return sg * (spring + damp), sg * spring
