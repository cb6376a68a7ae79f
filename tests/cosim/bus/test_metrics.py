"""The table of reported numbers (cosim/bus/metrics.py): one name per number, old names read."""
from cosim.bus.metrics import ENERGY, GROWTH_RATE, METRICS, current_names


def test_every_metric_has_a_unique_name_a_unit_and_a_description():
    assert len({m.name for m in METRICS.values()}) == len(METRICS)
    assert all(m.unit and m.description and m.symbol for m in METRICS.values())


def test_an_older_versions_names_are_read_as_todays_and_never_override_them():
    old = {"sigma_per_s": -0.1, "energy_j": 12.5, "status": "ok"}
    assert current_names(old) == {GROWTH_RATE.name: -0.1, ENERGY.name: 12.5, "status": "ok"}
    both = {"energy_j": 1.0, ENERGY.name: 2.0}
    assert current_names(both) == both                 # today's name wins, nothing dropped


def test_the_tune_requirements_take_units_and_descriptions_from_the_table():
    from cosim.studies.tune.spec import METRICS as TUNE
    for name, metric in TUNE.items():
        assert metric.unit == METRICS[name].unit and \
            metric.description == METRICS[name].description
