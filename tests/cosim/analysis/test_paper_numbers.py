"""Paper numbers pinned: critical speeds, kinds and frequencies of the five reference cases.

E = empty, F = full, E/F = front empty + trailer full (Table 1 loads; the paper's Figs. 17–19 and
maps). The pinned values are this project's derivation (corrected eq. 13 with the total mass m
in row 1, ../shared/specs/vehicle.md); each is also recomputed independently here by brentq on
the largest real part of numpy eigenvalues of M⁻¹A from ``vehicle_model.linear.linear_model``,
so a change in either the Routh–Hurwitz scan or the model shows up. A changed pin must be
explained in the commit that changes it.
"""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import cosim
from vehicle_model import linear_model, load_case

V_ATOL_KMH = 0.05       # issue 15: the pins hold to 0.05 km/h and 0.002 Hz
F_ATOL_HZ = 0.002

CASES = [  # name, load, c [N m s/rad], k, v_crit [km/h], kind, frequency [Hz]
    ("E", "empty", 0, 0, 39.049, "hopf", 0.1854),
    ("F", "full", 0, 0, 32.408, "hopf", 0.1559),
    ("E/F", "front_empty_trailer_full", 0, 0, 28.487, "hopf", 0.1634),
    ("E/F, k = 15 000 N m/deg", "front_empty_trailer_full", 0, "15000 N*m/deg", 56.964,
     "divergence", 0.0),
    ("E, c = 1e5", "empty", 1e5, 0, 85.719, "hopf", 0.1006),
]


def _lead(params, c, k):
    def f(v_kmh):
        return np.linalg.eigvals(linear_model(params, v_kmh / 3.6, c, k).state_matrix()).real.max()
    return f


@pytest.mark.parametrize("name, load, c, k, v_pin, kind, f_pin", CASES, ids=[c[0] for c in CASES])
def test_critical_speed_is_pinned_and_matches_an_eigenvalue_root(name, load, c, k, v_pin, kind,
                                                                 f_pin):
    res = cosim.critical_speed(load, c, k)
    assert res.kind == kind
    assert res.v_crit_kmh == pytest.approx(v_pin, abs=V_ATOL_KMH)
    assert res.frequency_hz == pytest.approx(f_pin, abs=F_ATOL_HZ)
    k_si = 15000 * 180 / math.pi if isinstance(k, str) else k
    lead = _lead(load_case(load), c, k_si)
    assert lead(v_pin - 1) < 0 < lead(v_pin + 1)          # stable below, unstable above
    v_ref = brentq(lead, v_pin - 1, v_pin + 1, xtol=1e-6)
    # the scan refines by bisection to far below 0.01 km/h (docs/model-notes.md)
    assert res.v_crit_kmh == pytest.approx(v_ref, abs=1e-3)
    ev = np.linalg.eigvals(linear_model(load_case(load), v_ref / 3.6, c, k_si).state_matrix())
    crossing = ev[np.argmax(ev.real)]
    assert abs(crossing.imag) / (2 * math.pi) == pytest.approx(res.frequency_hz, abs=1e-4)
    assert (abs(crossing.imag) > 1e-3) == (kind == "hopf")   # Hopf: a complex pair crosses
