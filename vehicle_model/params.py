"""Vehicle parameters of the pusher articulated bus (paper Table 1).

All values are SI: masses in kg, inertias in kg m^2, lengths in m, cornering
stiffnesses in N/rad (Table 1 prints kN/rad), frontal area in m^2.

Geometry (front-section frame, x forward): axle 1 is ``a_F`` ahead of G_F,
axle 2 is ``b_F`` behind G_F, the pivot is ``d`` behind G_F, G_R is ``a_R``
behind the pivot and the trailer axle ``l_R`` behind the pivot, so
``b_R = l_R - a_R`` (Table 1: b_R = 0, the engine sits over the trailer axle).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

PASSENGER_MASS_KG = 75.0
N_PASSENGERS_FRONT_MAX = 87
N_PASSENGERS_TRAILER_MAX = 71

#: Table 1, empty → full values of each section.
M_F_EMPTY_KG, M_F_FULL_KG = 15873.0, 22398.0
J_F_EMPTY, J_F_FULL = 136000.0, 190000.0
M_R_EMPTY_KG, M_R_FULL_KG = 12127.0, 17452.0
J_R_EMPTY, J_R_FULL = 57000.0, 81000.0

#: Named load cases: (passengers in the front section, passengers in the trailer).
LOAD_CASES = {
    "empty": (0, 0),
    "full": (N_PASSENGERS_FRONT_MAX, N_PASSENGERS_TRAILER_MAX),
    "front_empty_trailer_full": (0, N_PASSENGERS_TRAILER_MAX),
    "front_full_trailer_empty": (N_PASSENGERS_FRONT_MAX, 0),
}

GRAVITY_MPS2 = 9.80665

#: Lowest speed at which the single-track model is evaluated [m/s]; the slip
#: angles divide by the forward speed, so speeds at or below this are rejected.
MIN_SPEED_MPS = 0.1


@dataclass(frozen=True)
class VehicleParams:
    """Parameters of the 4-dof single-track model (SI units).

    Parameters
    ----------
    m_F, m_R : float
        Masses of the front section and of the trailer [kg].
    J_F, J_R : float
        Yaw inertias about the own centres of mass [kg m^2].
    a_F, b_F, d : float
        Axle 1 ahead of G_F, axle 2 behind G_F, pivot behind G_F [m].
    l_R, a_R : float
        Pivot to trailer axle and pivot to G_R [m]; ``a_R <= l_R``.
    C1, C2, C3 : float
        Axle cornering stiffnesses [N/rad].
    S, Cx : float
        Frontal area [m^2] and drag coefficient [-] of the drag F_A = ½ρSCx u².
    rho_air : float
        Air density [kg/m^3].
    tyre : str
        ``"linear"`` (eq. 14, F_yi = C_i α_i; default) or ``"magic"``: a Magic-Formula curve
        F_yi = D sin(C atan(B α − E (B α − atan(B α)))) per axle with D = μ F_zi (the static
        vertical load of the axle, :meth:`axle_loads_n`) and B = C_i / (C D), so that its
        slope at zero slip is C_i: the linear model and the maps stay exact at small slip.
    mu, tyre_C, tyre_E : float
        Friction coefficient [-], shape factor C [-] (> 1: the force peaks at μ F_z and
        falls to D sin(C π/2) at large slip) and curvature factor E [-] of the magic tyre.
    """

    m_F: float = M_F_EMPTY_KG
    m_R: float = M_R_EMPTY_KG
    J_F: float = J_F_EMPTY
    J_R: float = J_R_EMPTY
    a_F: float = 2.22
    b_F: float = 3.68
    d: float = 5.57
    l_R: float = 4.10
    a_R: float = 4.10
    C1: float = 166e3
    C2: float = 120e3
    C3: float = 152e3
    S: float = 8.0
    Cx: float = 1.15
    rho_air: float = 1.225
    tyre: str = "linear"
    mu: float = 0.8
    tyre_C: float = 1.3
    tyre_E: float = 0.0
    load_case: str = field(default="empty", compare=False)

    def __post_init__(self):
        problems = _problems(self)
        if problems:
            raise ValueError("invalid vehicle parameters: " + "; ".join(problems))

    @property
    def b_R(self) -> float:
        """Distance G_R to the trailer axle [m] (positive: G_R ahead of the axle)."""
        return self.l_R - self.a_R

    @property
    def m(self) -> float:
        """Total mass m = m_F + m_R [kg]."""
        return self.m_F + self.m_R

    def replace(self, **changes) -> "VehicleParams":
        """Copy with fields changed; unknown names raise ``ValueError`` listing valid ones."""
        unknown = sorted(set(changes) - set(field_names()) - set(TEXT_FIELDS))
        if unknown:
            raise ValueError(f"unknown vehicle parameter(s) {unknown}; valid: {field_names()}")
        return dataclasses.replace(self, **changes)

    def axle_loads_n(self) -> tuple[float, float, float]:
        """Static vertical loads F_z1, F_z2, F_z3 of the axles [N] (straight running).

        The trailer rests on its axle and on the pivot (P = m_R g b_R / l_R); the front
        section carries P at the pivot, d behind G_F (moments about axle 2).
        """
        pivot = self.m_R * GRAVITY_MPS2 * self.b_R / self.l_R
        fz3 = self.m_R * GRAVITY_MPS2 * self.a_R / self.l_R
        fz1 = (self.m_F * GRAVITY_MPS2 * self.b_F + pivot * (self.b_F - self.d)) \
            / (self.a_F + self.b_F)
        return fz1, self.m_F * GRAVITY_MPS2 + pivot - fz1, fz3

    def drag_force_n(self, speed_mps: float) -> float:
        """Aerodynamic drag F_A = ½ ρ S C_x u² [N]."""
        return 0.5 * self.rho_air * self.S * self.Cx * speed_mps**2


def field_names() -> list[str]:
    """Names of the numeric parameters that ``--set`` accepts."""
    return [f.name for f in dataclasses.fields(VehicleParams) if f.name not in TEXT_FIELDS]


#: the parameters that are words, not numbers
TEXT_FIELDS = ("load_case", "tyre")
TYRES = ("linear", "magic")


def _problems(p: VehicleParams) -> list[str]:
    out = []
    for name in ("m_F", "m_R", "J_F", "J_R", "a_F", "b_F", "d", "l_R", "C1", "C2", "C3",
                 "S", "rho_air"):
        value = getattr(p, name)
        if not value > 0:
            out.append(f"{name} = {value!r} must be > 0")
    for name in ("a_R", "Cx"):
        value = getattr(p, name)
        if not value >= 0:
            out.append(f"{name} = {value!r} must be >= 0")
    if p.tyre not in TYRES:
        out.append(f"tyre = {p.tyre!r}: use one of {list(TYRES)}")
    if p.tyre == "magic":
        if not p.mu > 0 or not p.tyre_C > 0 or not p.tyre_E <= 1:
            out.append(f"magic tyre: need mu > 0, tyre_C > 0, tyre_E <= 1 (mu = {p.mu!r}, "
                       f"tyre_C = {p.tyre_C!r}, tyre_E = {p.tyre_E!r})")
        elif min(p.axle_loads_n()) <= 0:
            out.append(f"magic tyre: an axle carries no load ({p.axle_loads_n()} N); check "
                       "a_F, b_F, d, a_R, l_R")
    if p.a_R > p.l_R * (1 + 1e-12):
        out.append(f"a_R = {p.a_R} must be <= l_R = {p.l_R} (G_R cannot lie behind the trailer axle)")
    return out


def validate_speed(speed_mps: float, name: str = "speed_mps") -> float:
    """Return ``speed_mps`` if it exceeds :data:`MIN_SPEED_MPS`, else raise ``ValueError``."""
    if not speed_mps > MIN_SPEED_MPS:
        raise ValueError(f"{name} = {speed_mps!r} m/s must be > {MIN_SPEED_MPS} m/s "
                         "(the slip angles divide by the forward speed)")
    return float(speed_mps)


def with_passengers(n_front: int, n_trailer: int, base: VehicleParams | None = None) -> VehicleParams:
    """Vehicle with ``n_front``/``n_trailer`` passengers of 75 kg each.

    The inertia of each section is interpolated linearly between its empty and
    full Table 1 values in the fraction of seats taken.
    """
    for name, n, n_max in (("n_front", n_front, N_PASSENGERS_FRONT_MAX),
                           ("n_trailer", n_trailer, N_PASSENGERS_TRAILER_MAX)):
        if not 0 <= n <= n_max or int(n) != n:
            raise ValueError(f"{name} = {n!r} must be an integer in [0, {n_max}]")
    f_front = n_front / N_PASSENGERS_FRONT_MAX
    f_trailer = n_trailer / N_PASSENGERS_TRAILER_MAX
    base = base or VehicleParams()
    return dataclasses.replace(
        base,
        m_F=M_F_EMPTY_KG + PASSENGER_MASS_KG * n_front,
        m_R=M_R_EMPTY_KG + PASSENGER_MASS_KG * n_trailer,
        J_F=J_F_EMPTY + f_front * (J_F_FULL - J_F_EMPTY),
        J_R=J_R_EMPTY + f_trailer * (J_R_FULL - J_R_EMPTY),
        load_case=f"{n_front}+{n_trailer} passengers",
    )


def load_case(name: str) -> VehicleParams:
    """Table 1 vehicle in the named load case (see :data:`LOAD_CASES`)."""
    if name not in LOAD_CASES:
        raise ValueError(f"unknown load case {name!r}; valid: {sorted(LOAD_CASES)}")
    return dataclasses.replace(with_passengers(*LOAD_CASES[name]), load_case=name)


def with_b_R_fraction(p: VehicleParams, fraction: float) -> VehicleParams:
    """Move G_R forward so that b_R = ``fraction`` · l_R, keeping l_R (Figs. 9b, 10)."""
    if not 0 <= fraction <= 1:
        raise ValueError(f"b_R fraction = {fraction!r} must be in [0, 1]")
    return p.replace(a_R=p.l_R * (1 - fraction))


def with_l_R(p: VehicleParams, l_R: float) -> VehicleParams:
    """Trailer of length ``l_R`` with b_R = 0 (G_R over the axle, Fig. 11)."""
    if not l_R > 0:
        raise ValueError(f"l_R = {l_R!r} m must be > 0")
    return p.replace(l_R=l_R, a_R=l_R)


def scale_inertia(p: VehicleParams, factor: float, part: str = "all") -> VehicleParams:
    """Scale masses and yaw inertias by ``factor`` for ``part`` in {all, front, trailer}."""
    if not factor > 0:
        raise ValueError(f"mass scale factor = {factor!r} must be > 0")
    changes = {}
    if part in ("all", "front"):
        changes.update(m_F=p.m_F * factor, J_F=p.J_F * factor)
    if part in ("all", "trailer"):
        changes.update(m_R=p.m_R * factor, J_R=p.J_R * factor)
    if not changes:
        raise ValueError(f"part = {part!r} must be one of 'all', 'front', 'trailer'")
    return p.replace(**changes)
