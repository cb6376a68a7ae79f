"""The charts' numbers (cosim.studies.charts.rounded): those of ``float(f"{x:.5g}")``, the
text's rounding to 5 significant digits, bit for bit (signs of zero included), computed in
numpy; NaN and ±inf as null."""
import math

import numpy as np
import pytest

from cosim.studies.charts import rounded


def _text_way(values) -> list:
    return [float(f"{x:.5g}") if math.isfinite(x) else None
            for x in np.asarray(values, dtype=float).tolist()]


def _same(a, b) -> bool:
    return all(p == q and (p is None or math.copysign(1, p) == math.copysign(1, q))
               for p, q in zip(a, b)) and len(a) == len(b)


RNG = np.random.default_rng(7)
CASES = {
    "every magnitude": RNG.standard_normal(50000) * 10.0 ** RNG.integers(-40, 40, 50000),
    "whole numbers (ties at 5 digits)": np.round(RNG.uniform(-1e6, 1e6, 20000)),
    "halves of the fifth digit": (RNG.integers(-99999, 99999, 20000) + 0.5)
    / 10.0 ** RNG.integers(0, 9, 20000),
    "next to powers of ten": np.concatenate([np.nextafter(10.0 ** np.arange(-30, 30), 0),
                                             10.0 ** np.arange(-30, 30),
                                             np.nextafter(10.0 ** np.arange(-30, 30), 2e30)]),
    "edges": np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324, 1e-310, 1.7e308, -1.7e308,
                       1.00005, 9.99995, 99999.5, 12345.5, 123455.0, 1e22, 1e23, 1 / 3]),
}


@pytest.mark.parametrize("name", CASES)
def test_the_charts_numbers_are_the_texts(name):
    assert _same(rounded(CASES[name]), _text_way(CASES[name]))


def test_lists_and_nulls():
    assert rounded([1.234567, None, float("nan"), 2e-7]) == [1.2346, None, None, 2e-7]
    assert rounded([]) == []
