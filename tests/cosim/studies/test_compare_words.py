"""The words of compare's report cells: the same as `buscosim run` (issue 33, item 12)."""
from cosim.studies.compare.report import _cell, _mark


def _row(**kw):
    base = dict(design="A", load="empty", speed_kmh=60.0, status="ok", verdict="oscillatory",
                mode="oscillatory", marginal=False, growth_rate_per_s=0.2, settling_time_s=None,
                failed_at_s=None, error=None)
    return base | kw


def test_a_jackknifed_case_is_called_jackknifed_not_unstable():
    rows = [_row(status="terminated", failed_at_s=17.43, error="jackknifed: |theta| > 60 deg")]
    cell = _cell(rows, "A", "empty", 60)
    assert cell.startswith("**jackknifed** at t = 17.4 s") and "unstable" not in cell
    assert "grew at σ = +0.200 1/s" in cell
    assert _mark(rows, "A", "empty", 60) == "**jackknifed**"


def test_marginal_cases_keep_the_word_in_the_summary():
    rows = [_row(verdict="stable", growth_rate_per_s=-0.004, marginal=True)]
    assert _mark(rows, "A", "empty", 60) == "stable (marginal)"
    rows = [_row(growth_rate_per_s=0.004, marginal=True)]
    assert _mark(rows, "A", "empty", 60) == "**unstable (marginal)**"
    assert "marginal" in _cell(rows, "A", "empty", 60)
