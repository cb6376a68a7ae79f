"""`inspect` tells what `run` would find (issue 32, item 7): the problems on stdout, counted
once; the library loaded and the standard's functions resolved; foreign-platform FMUs shown
with their variables and what they carry."""
import json

import pytest

from ...util import DATA, build_c_fmu, cli, rewrite_fmu


def test_problems_are_counted_once_on_stdout(kv_fmu, tmp_path):
    bad = rewrite_fmu(kv_fmu, tmp_path / "bad.fmu", lambda n, d: d.replace(
        b'<InitialUnknowns><Unknown index="3"/></InitialUnknowns>', b"")
        if n == "modelDescription.xml" else d)
    r = cli("inspect", bad)
    assert r.returncode == 0, r.stderr
    assert "validation problems: 1 (runs only with --accept-problems)" in r.stdout
    assert "InitialUnknowns" in r.stdout and "InitialUnknowns" not in r.stderr
    assert "validation problems: none" not in r.stdout and "runs here: yes" in r.stdout


def test_a_missing_function_of_the_standard_is_named_exit_2(tmp_path):
    fmu = build_c_fmu(tmp_path, "missing_fn_fmu")
    r = cli("inspect", fmu)
    assert r.returncode == 2, r.stdout
    assert "runs here: no: the library lacks 1 function(s) FMI 2.0 co-simulation requires: " \
        "fmi2DeSerializeFMUstate" in r.stdout
    assert "u_rad" in r.stdout                               # the variables are still shown
    data = json.loads(cli("inspect", "--json", fmu).stdout)
    assert data["runs_here"] is False and "fmi2DeSerializeFMUstate" in data["cannot_run"]


def test_a_library_that_cannot_load_is_named(kv_fmu, tmp_path):
    broken = rewrite_fmu(kv_fmu, tmp_path / "broken.fmu",
                         lambda n, d: b"\x7fELF not really" if n.endswith(".so") else d)
    r = cli("inspect", broken)
    assert r.returncode == 2 and "runs here: no: the library cannot be loaded" in r.stdout


def test_a_windows_only_fmu_is_shown_with_its_platforms(kv_fmu, tmp_path):
    win = tmp_path / "win.fmu"
    import zipfile
    with zipfile.ZipFile(kv_fmu) as zin, zipfile.ZipFile(win, "w") as zout:
        for n in zin.namelist():
            data = zin.read(n)
            zout.writestr(n.replace("binaries/linux64/kv_joint.so", "binaries/win64/kv_joint.dll"),
                          data)
        zout.writestr("sources/kv_joint.c", b"/* the model */")
    r = cli("inspect", win)
    assert r.returncode == 2
    assert "platforms: win64, sources" in r.stdout and "Mz" in r.stdout
    assert "runs here: no: no binary for linux64 (has: win64, sources)" in r.stdout
    run = cli("run", "--joint", win, "--dry-run", "--joint-map", "theta_rad=phi")
    assert run.returncode == 2 and "the FMU has: win64, sources" in run.stderr, run.stderr
    # with sources it can be compiled here: the error gives the command (issue 43)
    assert f"buscosim build-fmu {win} --out {tmp_path / 'win_linux64.fmu'}" in run.stderr


@pytest.mark.parametrize("version", ["fmi2", "fmi3"])
def test_a_source_fmu_is_compiled_here_and_runs_like_the_shipped_binary(tmp_path, version):
    """Issue 32, item 7: the Reference FMU's sources without its binaries (a source FMU, as
    tools export for other platforms): inspect says it cannot run, build-fmu compiles it
    (FMI 3.0's buildDescription.xml, its definitions, no function prefix), and the copy
    runs like the original."""
    import zipfile

    import numpy as np
    import pandas as pd
    ref = DATA / "reference_fmus" / version / "BouncingBall.fmu"
    src = tmp_path / "bb_src.fmu"
    with zipfile.ZipFile(ref) as zin, zipfile.ZipFile(src, "w") as zout:
        for info in zin.infolist():
            if not info.filename.startswith("binaries/"):
                zout.writestr(info, zin.read(info.filename))
    r = cli("inspect", src)
    assert r.returncode == 2 and "(has: sources)" in r.stdout
    built = tmp_path / "bb.fmu"
    b = cli("build-fmu", src, "--out", built)
    assert b.returncode == 0, b.stderr
    assert "compiled " in b.stdout and "FUNCTION_PREFIX=" in b.stdout
    assert cli("inspect", built).returncode == 0
    out = {}
    for name, fmu in (("ref", ref), ("built", built)):
        sysfile = tmp_path / f"{name}.toml"
        sysfile.write_text(f'[experiment]\nstop_s = 1.0\nstep_s = 0.01\n'
                           f'[components.b]\nfmu = "{fmu}"\n')
        run = cli("run", "--system", sysfile, "--out", tmp_path / f"{name}.csv", "--quiet")
        assert run.returncode == 0, run.stderr
        out[name] = pd.read_csv(tmp_path / f"{name}.csv")
    # the same C sources through two compilers' -O2: equal to the last bits of the CSV's
    # 12 digits (the ball's bounces are events found by the FMU itself)
    np.testing.assert_allclose(out["built"]["b.h"], out["ref"]["b.h"], rtol=1e-9, atol=1e-12)


def test_an_fmu_without_sources_is_not_compiled(kv_fmu, tmp_path):
    r = cli("build-fmu", kv_fmu, "--out", tmp_path / "x.fmu")
    assert r.returncode == 2 and "no source files listed" in r.stderr
    assert not (tmp_path / "x.fmu").exists()
