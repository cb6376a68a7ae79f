"""Cylinder geometry of the two-cylinder articulation joint (../shared/specs/joint.md §2).

Barrel pins A_i = (x_A, σ_i y_A) on the front section, rod-eye pins
B_i(θ) = R(θ) (x_B, σ_i y_B) on the trailer ring, σ_L = +1, σ_R = −1. The lines
cross-connect the cylinders: X = left cap + right rod, Y = left rod + right cap.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple


@dataclass(frozen=True)
class Geometry:
    """Pin positions [m], cylinder sizes [m], volumes [m^3] and the end stop [rad]."""

    x_a_m: float = 0.95
    y_a_m: float = 0.30
    x_b_m: float = 0.0
    y_b_m: float = 0.30
    bore_m: float = 0.070
    rod_m: float = 0.040
    l_min_m: float = 0.69
    stroke_m: float = 0.52
    dead_volume_m3: float = 0.05e-3
    hose_volume_m3: float = 0.40e-3
    theta_stop_rad: float = math.radians(53.0)

    @property
    def area_cap_m2(self) -> float:
        return math.pi / 4 * self.bore_m ** 2

    @property
    def area_rod_m2(self) -> float:
        """Annulus area on the rod side."""
        return math.pi / 4 * (self.bore_m ** 2 - self.rod_m ** 2)

    def problems(self) -> list[str]:
        out = [f"{n} = {getattr(self, n)} must be > 0" for n in
               ("bore_m", "rod_m", "l_min_m", "stroke_m", "hose_volume_m3", "theta_stop_rad")
               if not getattr(self, n) > 0]
        if self.rod_m >= self.bore_m:
            out.append(f"rod_m = {self.rod_m} must be < bore_m = {self.bore_m}")
        if self.dead_volume_m3 < 0:
            out.append(f"dead_volume_m3 = {self.dead_volume_m3} must be >= 0")
        return out


class Kinematics(NamedTuple):
    """Cylinder lengths and lever arms, line volumes and displacements at one θ."""

    l_l: float
    l_r: float
    h_l: float      # dl_L/dθ [m/rad]
    h_r: float
    v_x: float      # line volumes [m^3]
    v_y: float
    d_x: float      # dV_X/dθ [m^3/rad]
    d_y: float


def _length_and_arm(g: Geometry, sigma: float, c: float, s: float) -> tuple[float, float]:
    bx = g.x_b_m * c - sigma * g.y_b_m * s
    by = g.x_b_m * s + sigma * g.y_b_m * c
    dx, dy = g.x_a_m - bx, sigma * g.y_a_m - by
    length = math.hypot(dx, dy)
    dbx = -g.x_b_m * s - sigma * g.y_b_m * c       # d(R B0)/dθ
    dby = g.x_b_m * c - sigma * g.y_b_m * s
    return length, -(dx * dbx + dy * dby) / length


def kinematics(g: Geometry, theta: float) -> Kinematics:
    """Lengths, lever arms, line volumes and displacements at articulation ``theta`` [rad]."""
    c, s = math.cos(theta), math.sin(theta)
    l_l, h_l = _length_and_arm(g, 1.0, c, s)
    l_r, h_r = _length_and_arm(g, -1.0, c, s)
    ac, ar, lmin, lmax = g.area_cap_m2, g.area_rod_m2, g.l_min_m, g.l_min_m + g.stroke_m

    def cap(length):
        return ac * max(length - lmin, 0.0) + g.dead_volume_m3

    def rod(length):
        return ar * max(lmax - length, 0.0) + g.dead_volume_m3
    v_x = cap(l_l) + rod(l_r) + g.hose_volume_m3
    v_y = rod(l_l) + cap(l_r) + g.hose_volume_m3
    return Kinematics(l_l, l_r, h_l, h_r, v_x, v_y, ac * h_l - ar * h_r, -ar * h_l + ac * h_r)
