"""Closed-form small-signal dynamic stiffness K(jω) at trim (../shared/specs/joint.md §7).

K(jω) = 2D0² jω / (jωC + 2G_XY + G_b + Y_a(jω)) + jω c_f + k_geo + k_mech, with
C the oil + hose compliance of one line, G_XY the X–Y conductance at trim, G_b
the bleed of one line to the common accumulator, Y_a the admittance of a
private accumulator behind its restriction. k(ω) = Re K, c(ω) = Im K / ω.
Valid with shuttle, checks and reliefs closed (small amplitude).
"""
from __future__ import annotations

import math

from . import components as comp
from .circuit import Circuit
from .geometry import kinematics


def line_compliance(circuit: Circuit) -> float:
    """C = V_X0 / β_e(p_c) [m^3/Pa]."""
    air, n_air, beta_hose = circuit.air
    beta = comp.effective_bulk_modulus(circuit.p_charge, circuit.temperature_k,
                                       circuit.hose_fraction, air, n_air, beta_hose)
    return circuit.v_line0 / beta


def _private_admittance(circuit: Circuit, omega: float) -> complex:
    acc = circuit._private_accumulator(0)
    if acc is None:
        return 0j
    v_pre, p_pre, p_ch, n = circuit.acc[acc]
    c_a = comp.charged_gas_volume(v_pre, p_pre, p_ch) / (n * p_ch)
    g_a = next(g for a, b, g, _ in circuit.laminar if {a, b} == {0, acc + 2})
    return 1j * omega * c_a / (1 + 1j * omega * c_a / g_a)


def dynamic_stiffness(circuit: Circuit, frequency_hz: float, speed_mps: float = 0.0) -> complex:
    """K(j 2π f) [N m/rad]; include the seal's viscous friction c_f as the circuit has it."""
    w = 2 * math.pi * frequency_hz
    g_xy = sum(g for a, b, g, _ in circuit.laminar if {a, b} == {0, 1})
    if circuit.prop:
        g_xy += circuit.valve_command(0.0, speed_mps)
    k0 = kinematics(circuit.geometry, 0.0)
    c_f = circuit.friction[2] * (k0.h_l ** 2 + k0.h_r ** 2)
    # geometric stiffness from the charge pressure (0 for the default parallel geometry)
    dh = 1e-6
    lpp = (kinematics(circuit.geometry, dh).h_l - kinematics(circuit.geometry, -dh).h_l) / (2 * dh)
    k_geo = -2 * (circuit.p_charge - comp.P_ATM_PA) * circuit.geometry.area_rod_m2 * lpp
    denom = 1j * w * line_compliance(circuit) + 2 * g_xy + circuit.bleed_per_line \
        + _private_admittance(circuit, w)
    return 2 * circuit.d0 ** 2 * 1j * w / denom + 1j * w * c_f + k_geo + circuit.k_mech
