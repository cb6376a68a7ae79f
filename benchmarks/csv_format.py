"""CSV rows of a trace: the stepping core's formatter against ``numpy.savetxt`` (issue 20).

A 60 s default-bus trace's shape (60 001 rows x 27 columns) of values of every magnitude,
formatted ``%.12g`` both ways, alternating rounds (the fastest counts: a shared, noisy
machine). Checks that the text is the same, then prints ns per value of each and
``speedup_vs_savetxt:`` (goal >= 5).
"""
import io
import time

import numpy as np

from _bench import size

ROWS, COLS, ROUNDS = size(60_001, 2001), 27, size(5, 1)


def main():
    from cosim.master.execution.core import format_rows_ascii
    rng = np.random.default_rng(20)
    values = rng.standard_normal((ROWS, COLS)) * 10.0 ** rng.integers(-8, 8, (ROWS, COLS))
    values[:, 0] = np.arange(ROWS) * 1e-3                  # time_s
    values[::97, 5] = 0.0
    if format_rows_ascii(values[:2]) is None:
        raise SystemExit("csv_format: the stepping core is not available (no C compiler)")
    best = {"core": float("inf"), "savetxt": float("inf")}
    for _ in range(ROUNDS):
        t = time.perf_counter()
        ours = format_rows_ascii(values)
        best["core"] = min(best["core"], time.perf_counter() - t)
        buf = io.StringIO()
        t = time.perf_counter()
        np.savetxt(buf, values, fmt="%.12g", delimiter=",")
        best["savetxt"] = min(best["savetxt"], time.perf_counter() - t)
    same = ours.decode("ascii") == buf.getvalue()
    n = ROWS * COLS
    print(f"{ROWS} rows x {COLS} columns, fastest of {ROUNDS} alternating rounds")
    print(f"core:    {best['core'] / n * 1e9:6.1f} ns a value")
    print(f"savetxt: {best['savetxt'] / n * 1e9:6.1f} ns a value")
    print(f"same_text: {same}")
    print(f"speedup_vs_savetxt: {best['savetxt'] / best['core']:.1f}")


if __name__ == "__main__":
    main()
