"""An FMU whose model description fails validation (issue 24, item 1): `inspect` lists it
with its problems as warnings; runs refuse it naming the way out; `--accept-problems` (or
`accept_problems = true` in a system file) runs it like fmpy with validation off, every problem
in the notices and the sidecar; what the master cannot live with stays an error."""
import json

import numpy as np
import pandas as pd
import pytest

from ...util import cli, rewrite_fmu

PROBLEM = "ModelStructure/InitialUnknowns does not contain the expected set of variables"


@pytest.fixture
def incomplete_fmu(kv_fmu, tmp_path):
    """kv_joint without its InitialUnknowns (as PythonFMU 0.7.0 writes some FMUs)."""
    return rewrite_fmu(kv_fmu, tmp_path / "incomplete.fmu", lambda n, d: d.replace(
        b'<InitialUnknowns><Unknown index="3"/></InitialUnknowns>', b"")
        if n == "modelDescription.xml" else d)


def test_inspect_lists_an_fmu_with_problems_and_names_them(incomplete_fmu):
    r = cli("inspect", "--json", incomplete_fmu)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert [p for p in data["problems"] if PROBLEM in p]
    assert {v["name"] for v in data["variables"]} >= {"phi", "phidot", "Mz", "c", "k"}
    text = cli("inspect", incomplete_fmu)
    assert text.returncode == 0 and "Mz" in text.stdout and PROBLEM in text.stdout


def _system(tmp_path, fmu, accept: bool):
    path = tmp_path / f"sys_{accept}.toml"
    path.write_text(f'[experiment]\nstop_s = 1.0\nstep_s = 0.01\n[components.j]\n'
                    f'fmu = "{fmu}"\n' + ("accept_problems = true\n" if accept else "")
                    + 'start = { c = 5e3, k = 2e4, phi = 2.0, phidot = 1.0 }\n')
    return path


def test_runs_refuse_it_and_accept_problems_runs_it_like_fmpy(incomplete_fmu, tmp_path):
    import fmpy
    refused = cli("run", "--system", _system(tmp_path, incomplete_fmu, False), "--quiet",
                  "--out", tmp_path / "no.csv")
    assert refused.returncode == 2 and PROBLEM in refused.stderr
    assert "--accept-problems, or accept_problems = true" in refused.stderr
    for how, system in (("file", _system(tmp_path, incomplete_fmu, True)),
                        ("option", _system(tmp_path, incomplete_fmu, False))):
        out = tmp_path / f"{how}.csv"
        r = cli("run", "--system", system, "--quiet", "--out", out,
                *(["--accept-problems"] if how == "option" else []))
        assert r.returncode == 0, r.stderr
        assert f"j (incomplete.fmu): 1 model description problem accepted: {PROBLEM}" in r.stderr
        side = json.loads(out.with_suffix(".json").read_text())
        assert PROBLEM in side["fmus"]["j"]["accepted_problems"][0]
        ours = pd.read_csv(out)
        ref = fmpy.simulate_fmu(str(incomplete_fmu), validate=False, stop_time=1.0,
                                step_size=0.01, output_interval=0.01, output=["Mz"],
                                start_values={"c": 5e3, "k": 2e4, "phi": 2.0, "phidot": 1.0})
        # the same FMU, inputs held at their starts: the same numbers to the CSV's 12 digits
        np.testing.assert_allclose(ours["j.Mz"], ref["Mz"], rtol=1e-11, atol=0)


def test_what_the_master_cannot_live_with_stays_an_error(kv_fmu, tmp_path):
    no_binary = rewrite_fmu(kv_fmu, tmp_path / "nobin.fmu",
                         lambda n, d: None if n.endswith(".so") else d)
    r = cli("run", "--system", _system(tmp_path, no_binary, True), "--quiet",
            "--accept-problems", "--out", tmp_path / "x.csv")
    assert r.returncode == 2 and "no binaries/linux64/kv_joint.so" in r.stderr
