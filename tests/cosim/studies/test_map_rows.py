"""A compare's map rows (c, k, V_crit per joint × load × speed): the critical speeds its
identification workers store are the ones the study's process would compute, and a record
without them (a resumed study of an earlier version) still gets them."""
import pytest

from cosim.studies.kernel import map_critical, map_rows

SPEEDS = [30.0, 40.0, 50.0, 60.0, 80.0]


def _ident(scheduled: bool) -> dict:
    ident = {"status": "ok", "id": {"empty": [12000.0, 3.0e5, 0.6], "full": [9000.0, 1e5, 0.5]},
             "scheduled": None}
    if scheduled:           # a valve that stiffens with speed
        ident["scheduled"] = [[load, v, c * (1 + v / 100), k, f] for load, (c, k, f)
                              in ident["id"].items() for v in SPEEDS]
    return ident


@pytest.mark.parametrize("scheduled", [False, True])
def test_stored_critical_speeds_give_the_same_rows(scheduled):
    plain = _ident(scheduled)
    stored = dict(plain, critical={"speeds_kmh": SPEEDS, **{
        load: list(map_critical(plain, load, SPEEDS)) for load in plain["id"]}})
    for load in plain["id"]:
        assert map_rows(stored, load, SPEEDS) == map_rows(plain, load, SPEEDS)
        assert map_rows(plain, load, SPEEDS)[40.0]["v_crit_kmh"] is not None


def test_stored_critical_speeds_of_other_speeds_are_not_used():
    plain = _ident(True)
    wrong = dict(plain, critical={"speeds_kmh": [30.0], "empty": [1.0, "hopf"]})
    assert map_rows(wrong, "empty", SPEEDS) == map_rows(plain, "empty", SPEEDS)
