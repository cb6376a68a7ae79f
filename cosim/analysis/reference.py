"""Monolithic reference: vehicle + linear joint integrated as one ODE (scipy, tight tolerances).

Used to measure the co-simulation error of the master: the same bus, joint
(M = c s + k θ) and gust, without any coupling by communication steps.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from vehicle_model.params import VehicleParams
from vehicle_model.physics import Inputs, derivative, straight_ahead_state


def monolithic(p: VehicleParams, speed_mps: float, c: float, k: float, gust_n: float,
               gust_start_s: float, gust_duration_s: float, t_eval, rtol: float = 1e-10):
    """States at ``t_eval`` (shape (len, 8)); the gust is a rectangular pulse on the trailer."""
    t_eval = np.asarray(t_eval, float)

    def f(force):
        def rhs(t, x):
            return derivative(x, Inputs(0.0, c * x[7] + k * x[3], force), p)
        return rhs
    edges = [t_eval[0], gust_start_s, gust_start_s + gust_duration_s, t_eval[-1]]
    forces = [0.0, gust_n, 0.0]
    x0 = np.array(straight_ahead_state(speed_mps))
    out = np.empty((len(t_eval), 8))
    for (a, b), force in zip(zip(edges, edges[1:]), forces):
        sel = (t_eval >= a) & (t_eval <= b)
        sol = solve_ivp(f(force), (a, b), x0, method="DOP853", rtol=rtol, atol=1e-13,
                        t_eval=t_eval[sel] if sel.any() else None, dense_output=False)
        if sel.any():
            out[sel] = sol.y.T
        x0 = solve_ivp(f(force), (a, b), x0, method="DOP853", rtol=rtol, atol=1e-13).y[:, -1]
    return out
