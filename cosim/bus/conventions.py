"""A supplier's conventions checked where a joint is first identified.

The most common mistake with a supplier's joint FMU is a convention the other way round:
the torque reported as the one acting *on* the trailer (it then drives the articulation
instead of resisting it), an angle scaled the wrong way round (``phi*57.3`` where the FMU
wants degrees, so the FMU sees θ 3283× too small and its torque vanishes), or θ̇ of the
opposite sign to θ. Each shows in the equivalent ``c`` and ``k`` of the joint (identified
by ``linearize``, or fitted on a run's trace): :func:`joint_problem` turns them into one
sentence naming the label, the option to fix and the likely cause. Every command says it
(a warning in ``run``/``linearize``/``map --fmu``, a flagged row in ``compare``, the error
of a sweep point or tune trial); none stops on it, since the bus with such a joint is still
a well-defined system whose result the user may want to see.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .interface import parse_joint_map

#: the smallest equivalent damping of the designs we ship (joint_A: 11 277 N m s/rad,
#: empty, 40 km/h, 0.1°, at the critical mode's 0.185 Hz; `buscosim linearize`)
SMALLEST_DESIGN_C_NMS_PER_RAD = 1.1e4
#: the critical mode of the bus, where the designs are identified [Hz]
CRITICAL_MODE_HZ = 0.185
#: a joint resists nothing below 1 % of that damping, and of its torque per rad at that
#: frequency (c ω ≈ 1.3e4 N m/rad) for the stiffness: far below any articulation damper
NO_TORQUE_C = 0.01 * SMALLEST_DESIGN_C_NMS_PER_RAD
NO_TORQUE_K = NO_TORQUE_C * 2 * math.pi * CRITICAL_MODE_HZ
_RAD_PER_DEG = math.pi / 180


@dataclass(frozen=True)
class JointProblem:
    """A convention that looks wrong: ``kind`` ('drives', 'no torque', 'theta_dot sign',
    'theta sign'), the sentence, and whether it is a mistake (``warning``) or may be meant
    (an unmapped joint resisting nothing: the paper's undamped bus)."""

    kind: str
    text: str
    warning: bool = True


def joint_problem(label: str, c_nms_per_rad, k_nm_per_rad, joint_map: str = "",
                  option: str = "--joint-map") -> JointProblem | None:
    """What the identified ``c`` [N m s/rad] and ``k`` [N m/rad] of a joint say of its
    conventions (None: nothing wrong).

    ``label`` names the joint (a compare label or the FMU file), ``joint_map`` is the map it
    ran with, ``option`` the option that fixes it in the command at hand (e.g.
    ``--joint-map-for s3/joint``)."""
    if c_nms_per_rad is None or k_nm_per_rad is None:
        return None
    c, k = float(c_nms_per_rad), float(k_nm_per_rad)
    if not (math.isfinite(c) and math.isfinite(k)):
        return None
    head = f"{label}: identified c = {c:.4g} N m s/rad, k = {k:.4g} N m/rad"
    try:
        mapping = parse_joint_map(joint_map)
    except ValueError:                     # the map's own error is said where it is parsed
        mapping = {}
    scaled = _angle_scale(head, mapping, option)
    if scaled:
        return scaled
    if abs(c) < NO_TORQUE_C and abs(k) < NO_TORQUE_K:
        return _no_torque(head, mapping, option)
    if (c < -NO_TORQUE_C or k < -NO_TORQUE_K) and c < NO_TORQUE_C and k < NO_TORQUE_K:
        # both terms drive (or one drives and the other is nil: then that one's input sign
        # alone does the same)
        alone = "theta_dot_radps" if abs(k) < NO_TORQUE_K else \
            "theta_rad" if abs(c) < NO_TORQUE_C else ""
        return JointProblem("drives", f"{head}: the torque drives the articulation instead "
                            f"of resisting it; it looks like the torque acting on the trailer: "
                            f"{_flip('torque_nm', mapping, option)}"
                            + (f" (or, if only {alone} has the other sign, to {alone})"
                               if alone else ""))
    if c < -NO_TORQUE_C:
        return JointProblem("theta_dot sign", f"{head}: negative damping with a positive "
                            f"stiffness: θ̇ has the opposite sign of θ; "
                            f"{_flip('theta_dot_radps', mapping, option)}")
    if k < -NO_TORQUE_K:
        return JointProblem("theta sign", f"{head}: negative stiffness with a positive damping: "
                            f"θ has the opposite sign of θ̇; {_flip('theta_rad', mapping, option)}")
    return None


def _flip(std: str, mapping: dict, option: str) -> str:
    """The fix of one sign: add ``*-1`` to (or drop it from) ``std``'s item of the map."""
    name, scale = mapping.get(std, (std, 1.0))
    fixed = f"{std}={name}" + ("" if -scale == 1 else f"*{-scale:g}")
    if scale < 0:
        return f"drop the *-1 of {std} in {option} ({fixed})"
    return f"add *-1 to {std} in {option} ({fixed})"


def _angle_scale(head: str, mapping: dict, option: str) -> JointProblem | None:
    """An input scaled by 180/π: ``theta_rad=phi*57.3`` says phi is in units of 57.3 rad,
    which no tool writes; for phi in degrees the scale is π/180."""
    for std in ("theta_rad", "theta_dot_radps"):
        name, scale = mapping.get(std, (std, 1.0))
        if abs(abs(scale) * _RAD_PER_DEG - 1) < 1e-3:
            ratio = abs(scale) / _RAD_PER_DEG
            return JointProblem("angle scale", f"{head}: the angle is scaled the wrong way "
                                f"round: {std}={name}*{scale:g} says {std} = {name} × "
                                f"{scale:g}, so an FMU in degrees sees θ {ratio:.0f}× too "
                                f"small; for {name} in degrees write {std}={name}*"
                                f"{math.copysign(_RAD_PER_DEG, scale):.7g} in {option}")
    return None


def _no_torque(head: str, mapping: dict, option: str) -> JointProblem:
    """A joint resisting nothing: a scale in the map, or (no map at all) a joint meant to
    resist nothing."""
    if not mapping:
        return JointProblem("no torque", f"{head}: the joint resists nothing (below 1 % of "
                            f"the smallest design we ship, c = {SMALLEST_DESIGN_C_NMS_PER_RAD:g}"
                            " N m s/rad): the undamped bus, if that is what it models; "
                            "otherwise check its parameters", warning=False)
    scales = ", ".join(f"{s}={n}*{f:g}" for s, (n, f) in mapping.items() if f != 1) or "none"
    return JointProblem("no torque", f"{head}: the joint resists nothing (below 1 % of the "
                        f"smallest design we ship): check the names and scales in {option} "
                        f"(scales: {scales}; a unit the wrong way round?)")


def fit_c_k(theta_rad, theta_dot_radps, torque_nm) -> tuple[float, float]:
    """Least-squares ``c``, ``k`` of ``torque ≈ c θ̇ + k θ`` over a run's trace
    (NaN, NaN where the joint never moved)."""
    a = np.column_stack([np.asarray(theta_dot_radps, float), np.asarray(theta_rad, float)])
    b = np.asarray(torque_nm, float)
    ok = np.all(np.isfinite(a), axis=1) & np.isfinite(b)
    a, b = a[ok], b[ok]
    if len(b) < 3 or not np.any(np.abs(a) > 0):
        return math.nan, math.nan
    (c, k), *_ = np.linalg.lstsq(a, b, rcond=None)
    return float(c), float(k)
