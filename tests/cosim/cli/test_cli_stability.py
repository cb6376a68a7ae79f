import csv
import json

from cosim.cli import main


def test_critical_speed_json(capsys):
    assert main(["critical-speed", "--load", "empty", "--c", "0", "--k", "0", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    # the E case of tests/cosim/analysis/test_paper_numbers.py (39.049 km/h, 0.1854 Hz)
    assert data["kind"] == "hopf" and abs(data["v_crit_kmh"] - 39.049) < 0.05
    assert abs(data["frequency_hz"] - 0.1854) < 0.002
    lead = complex(*data["eigenvalues"][0])
    assert len(data["eigenvalues"]) == 4 and abs(lead.real) < 1e-6


def test_critical_speed_none(capsys):
    assert main(["critical-speed", "--c", "1e5", "--c3", "300 kN/rad", "--v-max", "150",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data == {**data, "kind": "none", "v_crit_kmh": None}


def test_map_csv_and_plot(tmp_path, capsys):
    out = tmp_path / "t.csv"
    png = tmp_path / "m.png"
    rc = main(["map", "--load", "empty", "--c", "1e4", "--vary", "C1=-20%,0%,20%",
               "--v0", "0:150:151", "--c3", "50e3:300e3:26", "--csv", str(out), "--plot", str(png)])
    assert rc == 0
    rows = list(csv.DictReader(out.open()))
    assert set(rows[0]) == {"family", "value", "c3_n_per_rad", "v_crit_kmh", "kind"}
    assert {r["value"] for r in rows} == {"-20%", "0%", "20%"}
    # the base member's threshold at C3 = 150 kN/rad is the critical speed there (the CSV has
    # 4 decimals; the threshold refinement is far below 0.01 km/h)
    import cosim
    row = next(r for r in rows if r["value"] == "0%" and float(r["c3_n_per_rad"]) == 150e3)
    ref = cosim.critical_speed("empty", 1e4, 0, c3=150e3)
    assert row["kind"] == ref.kind == "hopf"
    assert abs(float(row["v_crit_kmh"]) - ref.v_crit_kmh) < 0.01
    assert png.stat().st_size > 10_000


def test_bad_inputs_exit_2(capsys, tmp_path):
    assert main(["critical-speed", "--set", "Cx1=3"]) == 2
    assert "valid names" in capsys.readouterr().err
    assert main(["map", "--vary", "c=abc"]) == 2
    assert main(["critical-speed", "--load", "heavy"]) == 2
    assert main(["map", "--csv", str(tmp_path / "missing" / "x.csv"),
                 "--v0", "0:100:11", "--c3", "50e3:300e3:3"]) == 4


def test_paper_claims_runs(capsys):
    assert main(["paper-claims"]) == 0
    out = capsys.readouterr().out
    assert "claims supported" in out and "Fig. 19" in out
