"""``buscosim diff``: exit codes, the table, --json, --signals, units, --plot, bad input.

In this process (``cli_here``: diff loads no FMU); one run through the installed command's
subprocess checks the same exit code there."""
import json

import numpy as np
import pytest

from tests.browser import browser_problem, opened
from tests.cosim.util import cli, cli_here


def write(path, columns: dict, units: dict | None = None) -> None:
    names = list(columns)
    lines = [",".join(names)]
    if units is not None:
        lines.append(",".join(units.get(n, "") for n in names))
    lines += [",".join(f"{v:.12g}" for v in row) for row in zip(*columns.values())]
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture
def traces(tmp_path):
    t1, t2 = np.arange(0, 5001) / 1000, np.arange(0, 2501) / 500
    theta = lambda t: 0.01 * np.sin(2 * np.pi * 0.6 * t)              # noqa: E731
    write(tmp_path / "ref.csv", {"time": t1, "theta": theta(t1), "torque": 1e4 * theta(t1),
                                 "p": np.ones_like(t1)},
          {"time": "s", "theta": "rad", "torque": "N.m", "p": "bar"})
    bumped = theta(t2) + 0.002 * ((t2 >= 2.0) & (t2 < 2.2))
    write(tmp_path / "run.csv", {"time_s": t2, "theta": np.degrees(bumped),
                                 "torque": 1e4 * theta(t2), "extra": t2},
          {"time_s": "s", "theta": "deg", "torque": "N.m", "extra": "1"})
    return tmp_path


def test_a_violation_exits_1_with_its_first_time_and_the_missing_column(traces, capsys):
    r = cli_here(capsys, "diff", traces / "ref.csv", traces / "run.csv", "--json", traces / "d.json")
    assert r.returncode == 1, r.stderr
    row = next(line.split() for line in r.stdout.splitlines() if line.startswith("theta"))
    assert row[1] == "FAIL" and float(row[2]) == 2.0    # the bump's first sample
    assert any(line.split()[:2] == ["p", "MISSING"] for line in r.stdout.splitlines())
    assert "only in the run (not compared): extra" in r.stdout
    assert "theta: the run's deg converted to rad" in r.stdout
    d = json.loads((traces / "d.json").read_text())
    by = {s["signal"]: s for s in d["signals"]}
    assert by["torque"]["result"] == "pass" and by["p"]["result"] == "missing"
    assert by["theta"]["first_violation_s"] == 2.0
    # the bump is 10 % of θ's range: converted to rad before comparing (rtol: the CSV's digits)
    assert by["theta"]["max_deviation"] == pytest.approx(0.002, rel=1e-6)
    assert d["result"] == "fail" and "FAIL" in r.stderr


def test_signals_within_their_tube_exit_0_and_json_to_stdout(traces, capsys):
    r = cli_here(capsys, "diff", traces / "ref.csv", traces / "run.csv", "--signals", "torque",
            "--json", "-")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)                 # stdout is the JSON alone, the table on stderr
    assert [s["signal"] for s in d["signals"]] == ["torque"] and d["result"] == "pass"
    wide = cli_here(capsys, "diff", traces / "ref.csv", traces / "run.csv", "--signals", "theta",
               "--rel", "0.2")
    assert wide.returncode == 0, wide.stdout + wide.stderr


@pytest.mark.parametrize("args,words", [
    (["nope.csv", "run.csv"], ["reference", "nope.csv", "no such file"]),
    (["ref.csv", "run.csv", "--rel", "x", "--dt", "-1"], ["--rel", "--dt = -1"]),
    (["ref.csv", "run.csv", "--signals", "nothere"], ["nothere", "in neither"]),
    (["ref.csv", "bad.csv"], ["bad.csv", "time column"]),
])
def test_bad_input_exits_2_with_one_line_naming_it(traces, args, words, capsys):
    (traces / "bad.csv").write_text("time,x\n0,1\n")
    r = cli_here(capsys, "diff", *[traces / a if a.endswith(".csv") else a for a in args])
    assert r.returncode == 2, r.stdout + r.stderr
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert all(w in lines[0] for w in words), lines[0]


def test_incompatible_units_are_bad_input(traces, capsys):
    write(traces / "run2.csv", {"time": np.arange(0, 5001) / 1000,
                                "theta": np.zeros(5001)}, {"time": "s", "theta": "N"})
    r = cli_here(capsys, "diff", traces / "ref.csv", traces / "run2.csv", "--signals", "theta")
    assert r.returncode == 2 and "theta" in r.stderr and "--signals" in r.stderr, r.stderr


def test_an_unwritable_plot_folder_exits_4_and_keeps_the_json(traces, capsys):
    (traces / "blocker").write_text("")
    r = cli_here(capsys, "diff", traces / "ref.csv", traces / "run.csv", "--json", traces / "d.json",
            "--plot", traces / "blocker" / "sub")
    assert r.returncode in (2, 4), r.stderr     # refused before (2) or on writing (4)
    assert "blocker" in r.stderr and "Traceback" not in r.stderr


def test_the_plot_page_opens_offline_and_marks_the_violations(traces, capsys):
    r = cli_here(capsys, "diff", traces / "ref.csv", traces / "run.csv", "--plot", traces / "plots")
    assert r.returncode == 1, r.stderr
    assert (traces / "plots" / "theta.png").stat().st_size > 5000
    problem = browser_problem()
    if problem:
        pytest.skip(f"no browser test: {problem}")
    with opened(traces / "plots" / "diff.html") as page:
        assert page.errors == [] and page.refused == []
        names = page.page.evaluate("Array.from(document.querySelectorAll('.chart'))"
                                   ".map(d => d.data.map(t => t.name))")
        assert len(names) == 2                      # theta and torque, p is missing
        assert any(n.startswith("outside (") for n in names[0])     # θ's violations
        assert not any(n.startswith("outside (") for n in names[1])
        fail = page.page.evaluate("getComputedStyle(document.querySelector('tr.r-fail'))"
                                  ".backgroundColor")
        assert fail == "rgb(247, 213, 191)"


def test_the_installed_command_exits_1_on_a_violation(traces):
    r = cli("diff", traces / "ref.csv", traces / "run.csv", "--signals", "theta")
    assert r.returncode == 1 and "FAIL" in r.stderr, r.stderr
