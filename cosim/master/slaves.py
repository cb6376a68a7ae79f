"""The in-process slave an FMU needs (FMI 2.0 or 3.0, co-simulation or Model Exchange)."""
from __future__ import annotations

from .fmu import Slave
from .fmu3 import Slave3
from .me import ModelExchangeSlave
from .modelinfo import ModelInfo


def make_slave(info: ModelInfo, instance_name: str):
    """The in-process slave an FMU needs: FMI 2.0 or 3.0, co-simulation or Model Exchange."""
    if info.interface == "model-exchange":
        return ModelExchangeSlave(info, instance_name)
    if info.fmi_version.startswith("3"):
        return Slave3(info, instance_name)
    return Slave(info, instance_name)
