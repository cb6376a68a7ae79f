"""Vectorized Routh–Hurwitz map vs a per-point eigenvalue loop, measured in one run.

Prints points/s of each and, last, ``speedup_vs_naive: <ratio>``.
"""
import time

import numpy as np

from cosim.analysis.stability import MapCase, classify_by_eigenvalues, classify_grid
from vehicle_model import load_case

from _bench import size


def main(n=size(1000, 40), n_naive=size(5000, 40), repeats=size(3, 1)):
    case = MapCase(load_case("empty"), 1e4, 3e4)
    v = np.linspace(1, 150, n)
    c3 = np.linspace(50e3, 300e3, n)
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        kinds = classify_grid(case, v, c3)
        best = min(best, time.perf_counter() - t)
    fast = kinds.size / best
    rng = np.random.default_rng(0)
    iv, ic = rng.integers(0, n, n_naive), rng.integers(0, n, n_naive)
    t = time.perf_counter()
    naive_kinds = [classify_by_eigenvalues(case, v[i], c3[j]) for i, j in zip(iv, ic)]
    naive = n_naive / (time.perf_counter() - t)
    agree = np.mean(np.array(naive_kinds) == kinds[iv, ic])
    print(f"grid {n} x {n}: vectorized {fast:.3e} points/s ({best * 1e3:.1f} ms)")
    print(f"per-point eigvals loop on {n_naive} sampled points: {naive:.3e} points/s")
    print(f"agreement on the sample: {100 * agree:.3f} %")
    print(f"speedup_vs_naive: {fast / naive:.0f}")


if __name__ == "__main__":
    main()
