"""Every slave implementation, and the tests' mock, satisfies cosim.master.slaves.contract.Slave.

Each one is built on a real FMU where it needs one (the Modelica Reference FMU Dahlquist,
FMI 2.0 and 3.0, CS and ME; the isolated slave in its worker) and driven through the
contract's call order; the step vocabulary is checked with tests/data/status_fmu (a
discard, and a discard with fmi2Terminated) in process and isolated alike.
"""
import inspect
import math

import pytest

from cosim.master.model.info import load_model_info
from cosim.master.slaves.contract import STEP_RESULTS, Slave
from cosim.master.slaves.fmi2 import Fmi2Slave
from cosim.master.slaves.fmi3 import Fmi3Slave
from cosim.master.slaves.isolated import IsolatedSlave
from cosim.master.slaves.model_exchange import ModelExchangeSlave

from ...mock import MockSlave, make_info
from ...util import DATA, build_c_fmu

REF = DATA / "reference_fmus"
MEMBERS = sorted({n for n in vars(Slave) if not n.startswith("_")} | set(Slave.__annotations__))


def _dahlquist(version, interface="co-simulation"):
    return load_model_info(REF / version / "Dahlquist.fmu", interface=interface)


MAKERS = {
    "fmi2-cs": lambda: Fmi2Slave(_dahlquist("fmi2"), "d"),
    "fmi3-cs": lambda: Fmi3Slave(_dahlquist("fmi3"), "d"),
    "fmi2-me": lambda: ModelExchangeSlave(_dahlquist("fmi2", "model-exchange"), "d"),
    "fmi3-me": lambda: ModelExchangeSlave(_dahlquist("fmi3", "model-exchange"), "d"),
    "isolated": lambda: IsolatedSlave(_dahlquist("fmi2"), "d", timeout_s=None),
    "mock": lambda: MockSlave(make_info("m", outputs=["x"]), "m",
                              lambda t, h, inputs: {"x": t + h}),
}


@pytest.fixture(params=sorted(MAKERS))
def slave(request):
    s = MAKERS[request.param]()
    yield request.param, s
    s.close()


def test_every_member_of_the_contract_is_there_with_its_parameters(slave):
    kind, s = slave
    for name in MEMBERS:
        assert hasattr(s, name), f"{kind}: no {name}"
        spec = vars(Slave).get(name)
        if callable(spec):
            want = list(inspect.signature(spec).parameters)[1:]
            got = list(inspect.signature(getattr(s, name)).parameters)
            assert got[:len(want)] == want, \
                f"{kind}.{name}{tuple(got)} differs from the contract's {tuple(want)}"


def test_the_call_order_steps_with_the_one_vocabulary(slave):
    kind, s = slave
    ref = s.info.variables["x"].value_reference
    assert s.deadline_enforced is (kind == "isolated")
    assert (s.native_functions() is not None) is (kind in ("fmi2-cs", "fmi3-cs"))
    s.setup(0.0, 2.0, None)
    s.enter_initialization()
    s.exit_initialization()
    read, step = s.real_reader([ref]), s.stepper()
    for k in range(10):
        assert s.call_in_progress() is None
        assert step(0.1 * k, 0.1) == "ok"
        assert math.isfinite(read()[0])
    assert s.do_step(1.0, 0.1) in STEP_RESULTS
    assert s.health == "ok" and isinstance(s.log_tail(), str) and isinstance(s.stats(), dict)
    s.close()
    assert s.close_error is None


@pytest.fixture(scope="module")
def status_fmu(tmp_path_factory):
    return build_c_fmu(tmp_path_factory.mktemp("contract"), "status_fmu")


@pytest.mark.parametrize("isolated", [False, True], ids=["in-process", "isolated"])
@pytest.mark.parametrize("mode, result", [(1, "discard"), (4, "terminate")])
def test_a_discard_and_a_termination_request_are_the_same_words_everywhere(status_fmu, mode,
                                                                           result, isolated):
    info = load_model_info(status_fmu)
    s = IsolatedSlave(info, "s", timeout_s=None) if isolated else Fmi2Slave(info, "s")
    try:
        s.setup(0.0, 3.0)
        s.set_integer([info.variables["mode"].value_reference], [mode])
        s.enter_initialization()
        s.exit_initialization()
        step = s.stepper()
        words = [step(t, 1.0) for t in (0.0, 1.0, 2.0)]
        assert words == ["ok", "ok", result]
        if result == "terminate":
            assert s.last_successful_time() == pytest.approx(2.0, abs=1e-12)   # exact in C
    finally:
        s.close()
