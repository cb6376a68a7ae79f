"""A study's case (cosim/studies/case.py): one typed, frozen payload; each FMU named once
with its content; the same case after the trip as JSON (the isolated point's stdin) and
after its FMUs moved to a worker's copies."""
import dataclasses
import json

import pytest

from cosim.studies.case import Case, Fmu, Joint


def _case(tmp_path):
    (tmp_path / "map.txt").write_text("torque_nm=Mz*-1")
    return Case("compare-gust", Joint("s1/joint", "/a/joint.fmu", str(tmp_path / "map.txt"),
                                      ("joint.c=5e3",), "aa"),
                Fmu("/a/vehicle.fmu", "vv"), {"load": "full", "speed_kmh": 60.0},
                trace=str(tmp_path / "t.csv"))


def test_a_case_survives_json_and_is_frozen(tmp_path):
    case = _case(tmp_path)
    again = Case.from_dict(json.loads(json.dumps(case.as_dict())))
    assert again == case
    with pytest.raises(dataclasses.FrozenInstanceError):
        case.analysis = "other"


def test_shipped_fmus_and_their_copies(tmp_path):
    case = _case(tmp_path)
    assert case.shipped() == {"/a/joint.fmu": "aa", "/a/vehicle.fmu": "vv"}
    here = case.resolved({"aa": "/w/aa.fmu"})
    assert (here.joint.fmu, here.joint.sha256) == ("/w/aa.fmu", "aa")
    assert here.vehicle == case.vehicle
    assert here.joint.spec.fmu == "/w/aa.fmu" and here.joint.spec.params == ("joint.c=5e3",)
    # what the case reads, named by its fields (a joint map file among them), not found
    assert case.files_read() == ["/a/joint.fmu", "/a/vehicle.fmu",
                                 str((tmp_path / "map.txt").resolve())]
    local = dataclasses.replace(case, vehicle=Fmu("/a/vehicle.fmu"))
    assert local.shipped() == {"/a/joint.fmu": "aa"}     # no sha256: not shipped
