"""fmpy's classes with the function table read once (cosim.master.slaves.fmpy_classes):
against fmpy's own classes on the Reference FMUs (FMI 2.0 CS and ME, FMI 3.0 CS)."""
import fmpy
import pytest
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Slave

from cosim.master.slaves.fmpy_classes import bound

from ...util import DATA

REF = DATA / "reference_fmus"


def _table(fmu) -> dict:
    return {name: (f.__name__, list(f.argnames), tuple(f.argtypes), f.restype)
            for name, f in fmu._functions.items()}


def _make(cls, path, unzip):
    md = fmpy.read_model_description(str(path))
    ident = (md.coSimulation or md.modelExchange).modelIdentifier
    return cls(guid=md.guid, unzipDirectory=unzip, modelIdentifier=ident, instanceName="x")


@pytest.mark.parametrize("cls, version", [(FMU2Slave, "fmi2"), (FMU2Model, "fmi2"),
                                          (FMU3Slave, "fmi3")])
def test_later_instances_bind_the_table_fmpy_reads(cls, version, tmp_path):
    """The second and third instances of the bound class (the table reused) have fmpy's
    table, each with ctypes functions of its own library object."""
    path = REF / version / "Dahlquist.fmu"
    unzip = fmpy.extract(str(path), str(tmp_path / "x"))
    theirs = _make(cls, path, unzip)
    first, second, third = (_make(bound(cls), path, unzip) for _ in range(3))
    assert bound(cls) is bound(cls) and bound(cls).__name__ == cls.__name__
    assert isinstance(second, cls)
    assert _table(first) == _table(second) == _table(third) == _table(theirs)
    assert len(_table(theirs)) > 20
    assert all(second._functions[n] is not third._functions[n] for n in second._functions)
    assert all(second._functions[n] is getattr(second.dll, second._functions[n].__name__)
               for n in second._functions)


def test_a_bound_instance_runs_as_fmpys(tmp_path):
    """Dahlquist (FMI 2.0 CS) stepped by a reused-table instance: the numbers of fmpy's."""
    path = REF / "fmi2" / "Dahlquist.fmu"
    unzip = fmpy.extract(str(path), str(tmp_path / "x"))

    def run(cls):
        fmu = _make(cls, path, unzip)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        out = []
        for k in range(10):
            fmu.doStep(currentCommunicationPoint=0.1 * k, communicationStepSize=0.1)
            out.append(fmu.getReal([1])[0])
        fmu.terminate()
        fmu.freeInstance()
        return out
    run(bound(FMU2Slave))                           # the first instance reads the table
    assert run(bound(FMU2Slave)) == run(FMU2Slave)  # exact: the same code, the same calls
