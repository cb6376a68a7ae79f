"""The variables and C configuration of our native FMUs: linear joint, vehicle, hydraulic designs.

Names, causalities and start values are those of the PythonFMU shells
(``joint_model/fmu.py``, ``vehicle_model/fmu.py``); the vehicle's come from
:mod:`vehicle_model.interface`, the joint's from :mod:`cosim.bus.interface`.
"""
from __future__ import annotations

import re

from vehicle_model import interface as vehicle
from vehicle_model import params as vp

from .native_build import NativeModel, NativeVar

JOINT_IO = (
    NativeVar("theta_rad", causality="input", description="articulation angle [rad], CCW positive"),
    NativeVar("theta_dot_radps", causality="input", description="articulation rate [rad/s]"),
    NativeVar("speed_mps", causality="input", description="vehicle speed [m/s] (scheduled designs)"),
    NativeVar("torque_nm", causality="output",
              description="joint reaction torque [N m], resisting: M ~ c*s + k*theta"),
    NativeVar("p_x_pa", causality="output", description="pressure of line X [Pa abs]"),
    NativeVar("p_y_pa", causality="output", description="pressure of line Y [Pa abs]"),
    NativeVar("power_dissipated_w", causality="output", description="dissipated power [W]"),
    NativeVar("energy_dissipated_j", causality="output",
              description="dissipated energy since start [J]"),
)
#: the oil temperatures the joint model holds for [degC]: its viscosity law (Walther, ASTM
#: D341) and density are fitted for mineral hydraulic oil between these; a value outside is
#: a unit slip (353 meant as K, "80 K" as degC) more often than a climate
OIL_MIN_C, OIL_MAX_C = -40.0, 150.0
INPUT_ORDER = NativeVar("input_order", "Integer", start=2,
                        description="input path in a step: 1 first-order hold, 2 rate "
                                    "extrapolated from the previous step")


def linear_joint() -> NativeModel:
    """``joint_linear``: M = c s + k θ, optional series stiffness (Maxwell branch)."""
    params = (NativeVar("c_nms_per_rad", description="damping c [N m s/rad]"),
              NativeVar("k_nm_per_rad", description="stiffness k [N m/rad]"),
              NativeVar("k_series_nm_per_rad",
                        description="stiffness in series with the damper [N m/rad]; 0 = none"),
              INPUT_ORDER)
    return NativeModel("joint_linear", "joint_linear.c", "joint_linear.h", JOINT_IO + params,
                       "Linear (Kelvin-Voigt) articulation joint M = c*s + k*theta",
                       extra_sources=("joint_common.h",))


def vehicle_model() -> NativeModel:
    """``vehicle``: the nonlinear 4-dof single-track model with held speed."""
    default = vp.VehicleParams()
    from_load = ("m_F", "m_R", "J_F", "J_R")
    vs = [NativeVar(n, causality="input", description=d) for n, d in vehicle.INPUTS]
    vs += [NativeVar(n, causality="output", description=d) for n, d in vehicle.OUTPUTS]
    vs += [NativeVar(name, start=0.0 if field in from_load else getattr(default, field),
                     description=desc) for name, (field, desc) in vehicle.PARAMETERS.items()]
    vs += [NativeVar("load_case", "String", start="empty", description=", ".join(vp.LOAD_CASES)),
           NativeVar(vehicle.TYRE_PARAMETER, "String", start="linear",
                     description=vehicle.TYRE_DESCRIPTION),
           NativeVar("speed0_mps", start=40 / 3.6, description="initial (held) speed [m/s]"),
           NativeVar("theta0_rad", description="initial articulation [rad]"),
           NativeVar("max_substep_s", start=1e-3, description="largest RK4 step [s]"),
           NativeVar("theta_limit_deg", start=60.0,
                     description="|articulation| beyond which the bus has jackknifed and doStep "
                                 "fails (model validity) [deg]"),
           NativeVar("held_speed", "Integer", start=1,
                     description="1: traction holds the speed (default); 0: free, no traction")]
    cases = list(vp.LOAD_CASES)
    masses = [[getattr(vp.load_case(c), f) for f in from_load] for c in cases]
    config = "\n".join([
        f"#define N_LOAD_CASES {len(cases)}",
        f"#define MIN_SPEED_MPS {vp.MIN_SPEED_MPS!r}",
        f"#define GRAVITY_MPS2 {vp.GRAVITY_MPS2!r}",
        "static const char *const LOAD_CASE_NAMES[] = {" + ", ".join(f'"{c}"' for c in cases) + "};",
        f'#define LOAD_CASE_LIST "{", ".join(cases)}"',
        "static const double LOAD_CASE_MASSES[][4] = {"
        + ", ".join("{" + ", ".join(repr(float(x)) for x in row) + "}" for row in masses) + "};",
    ])
    return NativeModel("vehicle", "vehicle.c", "vehicle.h", tuple(vs),
                       "Nonlinear 4-dof single-track model of a pusher articulated bus (held speed)",
                       config, state_outputs=vehicle.STATE_OUTPUTS)


def c_identifier(name: str) -> str:
    """A design name as a C/FMU identifier (``joint_<name>``)."""
    return "joint_" + re.sub(r"\W", "_", name)


def _c_array(name: str, ctype: str, values) -> str:
    values = list(values) or [0]
    return f"static const {ctype} {name}[] = {{{', '.join(str(v) for v in values)}}};"


def hydraulic_joint(design) -> NativeModel:
    """A valve design as a native FMU: its structure in ``config.h``, its values as parameters.

    Every physical value of the design file (with the defaults of
    :data:`joint_model.design.DEFAULTS`) is an FMU parameter with its unit, so any
    tool can change it; which components exist and how they connect is compiled in.
    """
    from joint_model.design import DEFAULTS, value
    from joint_model.geometry import Geometry
    import dataclasses
    vs = list(JOINT_IO)
    vrs: dict = {}

    def par(name, start, desc="", **limits):
        vrs[name] = sum(1 for v in vs if v.type == "Real")
        vs.append(NativeVar(name, start=float(start), description=desc, **limits))
        return vrs[name]
    par("temperature_c", design.temperature_c, "oil temperature [degC]", min=OIL_MIN_C,
        max=OIL_MAX_C)
    par("friction_scale", 1.0, "factor on seal friction (0 = off) [-]")
    par("k_mech_nm_per_rad", design.k_mech_nm_per_rad, "mechanical centring spring [N m/rad]")
    par("max_substep_s", 1e-3, "largest internal BDF2 step [s]")
    par("charge_pressure_bar", design.charge_pressure_bar, "line charge pressure [bar g]")
    for f in dataclasses.fields(Geometry):
        par(f"geometry_{f.name}", getattr(design.geometry, f.name), "cylinder geometry")
    for kind in ("fluid", "friction", "end_stop"):
        for key in DEFAULTS[kind]:
            par(f"{kind}_{key}", value(kind, getattr(design, kind), key), kind)
    nodes = design.nodes
    acc_vr, acc_charge = [], []
    for a in design.accumulators:
        n = a["node"]
        acc_vr.append(par(f"accumulator_{n}_precharge_volume_l", a["precharge_volume_l"]))
        par(f"accumulator_{n}_precharge_pressure_bar", a["precharge_pressure_bar"])
        par(f"accumulator_{n}_polytropic_index", value("accumulator", a, "polytropic_index"))
        acc_charge.append(par(f"accumulator_{n}_charge_pressure_bar", a["charge_pressure_bar"])
                          if "charge_pressure_bar" in a else -1)
    partners = {line: {lam["b"] if lam["a"] == line else lam["a"] for lam in design.laminar
                       if line in (lam["a"], lam["b"])} for line in ("X", "Y")}
    common = (partners["X"] & partners["Y"]) - {"X", "Y"}
    private = {line: sorted(partners[line] - common - {"X", "Y"}) for line in ("X", "Y")}
    lam_vr, lam_mode, lam_bleed = [], [], []
    for k, lam in enumerate(design.laminar, 1):
        damping = "damping_nms_per_rad" in lam
        key = "damping_nms_per_rad" if damping else "conductance_m3_per_s_pa"
        lam_vr.append(par(f"laminar{k}_{key}", lam[key], f"restriction {lam['a']}-{lam['b']}"))
        for g in ("angle_gain_max", "angle_gain_from_deg", "angle_gain_to_deg"):
            par(f"laminar{k}_{g}", value("laminar", lam, g))
        lam_mode.append(int(damping))
        lam_bleed.append(int(not damping and "X" in (lam["a"], lam["b"])
                             and bool({lam["a"], lam["b"]} & common)))
    valve_vr = {"relief": [], "check": []}
    for kind, items in (("relief", design.relief), ("check", design.check)):
        for k, item in enumerate(items, 1):       # crack, full, area: consecutive references
            valve_vr[kind].append(par(f"{kind}{k}_crack_bar", item["crack_bar"],
                                      f"{kind} valve {item['a']}-{item['b']}"))
            par(f"{kind}{k}_full_bar", item["full_bar"])
            par(f"{kind}{k}_area_mm2", item["area_mm2"])
    rel_vr, chk_vr = valve_vr["relief"], valve_vr["check"]
    sh, pv = design.shuttle, design.proportional_valve
    sh_vr = -1
    if sh:
        sh_vr = par("shuttle_conductance_m3_per_s_pa", sh["conductance_m3_per_s_pa"])
        par("shuttle_override_bar", value("shuttle", sh, "override_bar"))
        par("shuttle_full_bar", value("shuttle", sh, "full_bar"))
    pv_vr = -1
    if pv:
        keys = ("c_low_nms_per_rad", "c_high_nms_per_rad", "v_low_kmh", "v_high_kmh",
                "angle_gain_max", "angle_gain_from_deg", "angle_gain_to_deg", "time_constant_s")
        for key in keys:                          # consecutive references from pv_vr
            vr = par(f"valve_{key}", value("proportional_valve", pv, key)
                     if key.startswith("angle") else pv[key])
            pv_vr = vr if key == keys[0] else pv_vr
    vs.append(INPUT_ORDER)
    idx = {n: i for i, n in enumerate(nodes)}

    def priv(line):
        return idx[private[line][0]] - 2 if private[line] else -1
    config = "\n".join([
        f"#define N_ACC {len(design.accumulators)}", f"#define N_LAM {len(design.laminar)}",
        f"#define N_RELIEF {len(design.relief)}", f"#define N_CHECK {len(design.check)}",
        f"#define HAS_SHUTTLE {int(bool(sh))}", f"#define HAS_PROP {int(bool(pv))}",
        _c_array("ACC_VR", "int", acc_vr), _c_array("ACC_VR_CHARGE", "int", acc_charge),
        _c_array("LAM_A", "int", [idx[x["a"]] for x in design.laminar]),
        _c_array("LAM_B", "int", [idx[x["b"]] for x in design.laminar]),
        _c_array("LAM_VR", "int", lam_vr), _c_array("LAM_DAMPING", "int", lam_mode),
        _c_array("LAM_BLEED", "int", lam_bleed),
        _c_array("RELIEF_A", "int", [idx[x["a"]] for x in design.relief]),
        _c_array("RELIEF_B", "int", [idx[x["b"]] for x in design.relief]),
        _c_array("RELIEF_TWO_WAY", "int", [int(bool(value("relief", x, "two_way")))
                                           for x in design.relief]),
        _c_array("RELIEF_VR", "int", rel_vr),
        _c_array("CHECK_A", "int", [idx[x["a"]] for x in design.check]),
        _c_array("CHECK_B", "int", [idx[x["b"]] for x in design.check]),
        _c_array("CHECK_VR", "int", chk_vr),
        f"#define SHUTTLE_Z {idx[sh['supply']] if sh else -1}", f"#define SHUTTLE_VR {sh_vr}",
        f"#define PROP_A {idx[pv['a']] if pv else -1}", f"#define PROP_B {idx[pv['b']] if pv else -1}",
        f"#define PROP_VR {pv_vr}",
        f"#define PRIV_ACC_X {priv('X')}", f"#define PRIV_ACC_Y {priv('Y')}",
    ])
    ident = c_identifier(design.name)
    return NativeModel(ident, "joint_hydraulic.c", "joint_hydraulic.h", tuple(vs),
                       f"Hydraulic articulation joint, design {design.name}: {design.description}",
                       config, extra_sources=("joint_common.h",),
                       resources=(("design.toml", open(design.source, "rb").read()),)
                       if design.source and not design.source.startswith("<") else ())


def design_paths(design) -> dict:
    """FMU parameter name -> where its value is in the design file (a path for
    :func:`joint_model.design.design_with`), for every parameter of :func:`hydraulic_joint`
    that comes from the design (not ``friction_scale`` and ``max_substep_s``)."""
    import dataclasses

    from joint_model.design import DEFAULTS
    from joint_model.geometry import Geometry
    out = {k: (k,) for k in ("temperature_c", "k_mech_nm_per_rad", "charge_pressure_bar")}
    out |= {f"geometry_{f.name}": ("geometry", f.name) for f in dataclasses.fields(Geometry)}
    out |= {f"{kind}_{key}": (kind, key) for kind in ("fluid", "friction", "end_stop")
            for key in DEFAULTS[kind]}
    for i, a in enumerate(design.accumulators):
        for key in ("precharge_volume_l", "precharge_pressure_bar", "polytropic_index")\
                + (("charge_pressure_bar",) if "charge_pressure_bar" in a else ()):
            out[f"accumulator_{a['node']}_{key}"] = ("accumulator", i, key)
    for i, lam in enumerate(design.laminar):
        key = "damping_nms_per_rad" if "damping_nms_per_rad" in lam else "conductance_m3_per_s_pa"
        for k in (key, "angle_gain_max", "angle_gain_from_deg", "angle_gain_to_deg"):
            out[f"laminar{i + 1}_{k}"] = ("laminar", i, k)
    for kind, items in (("relief", design.relief), ("check", design.check)):
        for i in range(len(items)):
            out |= {f"{kind}{i + 1}_{k}": (kind, i, k) for k in ("crack_bar", "full_bar", "area_mm2")}
    if design.shuttle:
        out |= {f"shuttle_{k}": ("shuttle", k) for k in
                ("conductance_m3_per_s_pa", "override_bar", "full_bar")}
    if design.proportional_valve:
        out |= {f"valve_{k}": ("proportional_valve", k) for k in
                ("c_low_nms_per_rad", "c_high_nms_per_rad", "v_low_kmh", "v_high_kmh",
                 "angle_gain_max", "angle_gain_from_deg", "angle_gain_to_deg", "time_constant_s")}
    return out


def hydraulic_joint_me(design) -> NativeModel:
    """:func:`hydraulic_joint` as an FMI 2.0 Model Exchange FMU: the same circuit equations
    (joint_hydraulic.c), integrated by the master's solver instead of the FMU's own BDF2.
    The states: both line pressures, each accumulator's gas volume, the proportional
    valve's conductance (designs that have one) and the dissipated energy."""
    import dataclasses
    cs = hydraulic_joint(design)
    names = ["state_p_x_pa", "state_p_y_pa"]
    names += [f"state_gas_volume_{a['node']}_m3" for a in design.accumulators]
    names += ["state_valve_conductance_m3_per_s_pa"] if design.proportional_valve else []
    names += ["state_energy_j"]
    states = tuple(NativeVar(n, causality="local", unit=_state_unit(n),
                             description="continuous state") for n in names)
    ders = tuple(NativeVar(f"der({n})", causality="local", unit=_state_unit(n) + "/s",
                           description=f"derivative of {n}") for n in names)
    return dataclasses.replace(cs, variables=cs.variables + states + ders, states=tuple(names),
                               description=cs.description + " (Model Exchange)")


def _state_unit(name: str) -> str:
    return {"pa": "Pa", "m3": "m3", "j": "J"}.get(name.rsplit("_", 1)[-1], "m3/(s.Pa)")
