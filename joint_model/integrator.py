"""Variable-step BDF2 with simplified Newton for the stiff hydraulic states (../shared/specs/joint.md §6).

BDF2 is L-stable, so the ≈80 µs pressure time constants of open valves are
damped rather than resolved, and unlike backward Euler it adds no numerical
damping of order k h/2 to stiff-spring designs. The first step (and the first
after a failure) is backward Euler. The previous state and step size are part
of the integrator state so that FMU get/set-state round-trips exactly.
"""
from __future__ import annotations

import math

import numpy as np


class StepFailed(ArithmeticError):
    """Newton did not converge even after splitting the step."""


class Bdf2:
    """Implicit fixed-step integrator of ``x' = f(x, τ)`` on lists of floats.

    Parameters
    ----------
    atol : list of float
        Absolute tolerance of each state (Newton stops when every correction is below).
    typical : list of float
        Typical magnitudes, for the finite-difference Jacobian increments.
    positive : sequence of int
        States that must stay > 0 (pressures); an iterate that violates it fails.
    rtol : float
        Relative part of the Newton tolerance.
    """

    MAX_SPLIT_LEVELS = 6

    def __init__(self, atol, typical, positive=(), rtol=1e-10):
        self.atol, self.typical, self.positive, self.rtol = list(atol), list(typical), tuple(positive), rtol
        self.n = len(self.atol)
        self.x: list = []
        self.x_prev: list | None = None
        self.h_prev = 0.0
        self._jac = None
        self._w = None
        self._gh = None
        self.stats = {"steps": 0, "rhs": 0, "jacobians": 0, "splits": 0}

    def reset(self, x) -> None:
        self.x, self.x_prev, self.h_prev = list(x), None, 0.0
        self._jac = self._w = self._gh = None

    # ------------------------------------------------------------------ state
    def get_state(self) -> dict:
        # the cached Jacobian is part of the state so that a restored run repeats bit for bit
        return {"x": list(self.x), "x_prev": None if self.x_prev is None else list(self.x_prev),
                "h_prev": self.h_prev, "jac": self._jac, "w": self._w, "gh": self._gh}

    def set_state(self, state: dict) -> None:
        self.x = list(state["x"])
        self.x_prev = None if state["x_prev"] is None else list(state["x_prev"])
        self.h_prev = float(state["h_prev"])
        self._jac, self._w, self._gh = state.get("jac"), state.get("w"), state.get("gh")

    # ------------------------------------------------------------------ stepping
    def advance(self, make_f, tau0: float, h: float) -> None:
        """Advance by ``h``; ``make_f(τ)`` gives the rhs ``f(x)`` with inputs at τ (step end)."""
        f = make_f(tau0 + h)
        if self.x_prev is None or self.h_prev <= 0:
            gamma, base, guess = 1.0, self.x, self.x
        else:
            w = h / self.h_prev
            gamma = (1 + w) / (1 + 2 * w)
            c1, c2 = (1 + w) ** 2 / (1 + 2 * w), w * w / (1 + 2 * w)
            base = [c1 * a - c2 * b for a, b in zip(self.x, self.x_prev)]
            guess = [a + w * (a - b) for a, b in zip(self.x, self.x_prev)]
        x_new = self._newton(f, base, gamma * h, guess)
        if x_new is None and guess is not self.x:
            x_new = self._newton(f, base, gamma * h, self.x)
        if x_new is None:
            self._split(make_f, tau0, h, 1)
            return
        self.x_prev, self.x, self.h_prev = self.x, x_new, h
        self.stats["steps"] += 1

    def _split(self, make_f, tau0: float, h: float, level: int) -> None:
        """Backward-Euler halves with interpolated inputs, then restart BDF2."""
        if level > self.MAX_SPLIT_LEVELS:
            raise StepFailed(f"Newton failed at τ = {tau0:.6g} s with h = {h:.3g} s after "
                             f"{self.MAX_SPLIT_LEVELS} step splittings")
        self.stats["splits"] += 1
        half = h / 2
        for k in range(2):
            tau = tau0 + k * half
            x_new = self._newton(make_f(tau + half), self.x, half, self.x)
            if x_new is None:
                self._split(make_f, tau, half, level + 1)
            else:
                self.x = x_new
        self.x_prev, self.h_prev = None, 0.0

    def _newton(self, f, base, gh, x0):
        for attempt in range(2):
            if self._jac is None or attempt == 1:
                self._jac = self._jacobian(f, x0)
                self._gh = None
            if self._gh != gh:
                m = np.eye(self.n) - gh * np.asarray(self._jac)
                self._w = np.linalg.inv(m).tolist()
                self._gh = gh
            x = self._iterate(f, base, gh, list(x0))
            if x is not None:
                return x
        return None

    def _iterate(self, f, base, gh, x):
        w, prev = self._w, math.inf
        atol, rtol, rng = self.atol, self.rtol, range(self.n)
        for it in range(10):
            fx = f(x)
            self.stats["rhs"] += 1
            r = [x[i] - base[i] - gh * fx[i] for i in rng]
            norm = 0.0
            for i in rng:
                row = w[i]
                dx = 0.0
                for j in rng:
                    dx -= row[j] * r[j]
                xi = x[i] + dx
                x[i] = xi
                e = (dx if dx > 0 else -dx) / (atol[i] + rtol * (xi if xi > 0 else -xi))
                if e > norm:
                    norm = e
            if norm != norm or norm == math.inf:
                return None
            for i in self.positive:
                if not x[i] > 0:
                    return None
            if norm <= 1.0:
                return x
            if it > 0 and norm > 0.5 * prev:
                return None          # converging too slowly: refresh the Jacobian
            prev = norm
        return None

    def _jacobian(self, f, x):
        self.stats["jacobians"] += 1
        f0 = f(x)
        cols = []
        for j in range(self.n):
            d = 1e-7 * max(abs(x[j]), self.typical[j])
            xp = list(x)
            xp[j] += d
            fp = f(xp)
            cols.append([(a - b) / d for a, b in zip(fp, f0)])
        self.stats["rhs"] += self.n + 1
        return [[cols[j][i] for j in range(self.n)] for i in range(self.n)]
