"""The runtime data of one FMU instance: typed slots of the outputs read and the inputs written.

Every FMI 2.0 type is read and written with its own function, keyed by (type, value
reference): Real through the slave's prebound reader and writer
(:class:`cosim.master.slaves.contract.Slave`),
Integer and Enumeration, Boolean and String through theirs. Slot values are Python
numbers (Boolean as 0/1 in arithmetic) or strings.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from cosim.master.errors import ModelError
from cosim.master.model.types import FAMILY, typed_start


class _Typed:
    """Value references of some slots grouped by FMI type, with their slot indices."""

    def __init__(self, variables):
        self.groups: dict = {}
        for slot, v in enumerate(variables):
            fam = "Integer" if FAMILY[v.type] == "Integer" else v.type
            self.groups.setdefault(fam, ([], []))
            self.groups[fam][0].append(slot)
            self.groups[fam][1].append(v.ref)
        self.only_real = set(self.groups) <= {"Real"}


@dataclass
class Instance:
    """Runtime data of one FMU instance: slots of the outputs read and inputs written."""

    name: str
    info: object
    slave: object                 # a cosim.master.slaves.contract.Slave
    out_names: list = field(default_factory=list)
    in_names: list = field(default_factory=list)

    def __post_init__(self):
        out_vars = [self.info.variables[n] for n in self.out_names]
        in_vars = [self.info.variables[n] for n in self.in_names]
        self.out_values = [typed_start(v) if v.type != "Real" else 0.0 for v in out_vars]
        self.out_prev = list(self.out_values)
        self.in_values = [typed_start(v) for v in in_vars]
        self._out, self._in = _Typed(out_vars), _Typed(in_vars)
        slave = self.slave
        self.step = slave.stepper()
        real_out = self._out.groups.get("Real", ([], []))
        real_in = self._in.groups.get("Real", ([], []))
        self._real_out_slots, self._real_in_slots = real_out[0], real_in[0]
        self._read_real = slave.real_reader(real_out[1]) if real_out[1] else list
        self._write_real = slave.real_writer(real_in[1]) if real_in[1] else (lambda v: None)
        self._read = self._read_real if self._out.only_real else self._read_mixed
        self._write = self._write_real if self._in.only_real else self._write_mixed

    @property
    def only_real(self) -> bool:
        """Whether every output read and input written is a Real."""
        return self._out.only_real and self._in.only_real

    def real_refs(self) -> tuple[list, list]:
        """Value references of the Real outputs and the Real inputs, in slot order."""
        return (self._out.groups.get("Real", ([], []))[1],
                self._in.groups.get("Real", ([], []))[1])

    def _read_mixed(self) -> list:
        values = list(self.out_values)
        for slot, v in zip(self._real_out_slots, self._read_real()):
            values[slot] = v
        for fam, (slots, vrs) in self._out.groups.items():
            if fam == "Real":
                continue
            got = {"Integer": self.slave.get_integer, "Boolean": self.slave.get_boolean,
                   "String": self.slave.get_string, "Binary": self.slave.get_binary}[fam](vrs)
            conv = {"Integer": int, "Boolean": lambda b: int(bool(b)), "String": str,
                    "Binary": str}[fam]
            for slot, v in zip(slots, got):
                values[slot] = conv(v)
        return values

    def _write_mixed(self, values) -> None:
        self._write_real([values[s] for s in self._real_in_slots])
        for fam, (slots, vrs) in self._in.groups.items():
            if fam == "Real":
                continue
            if fam == "Integer":
                self.slave.set_integer(vrs, [int(round(values[s])) for s in slots])
            elif fam == "Boolean":
                self.slave.set_boolean(vrs, [bool(values[s]) for s in slots])
            elif fam == "Binary":
                self.slave.set_binary(vrs, [str(values[s]) for s in slots])
            else:
                self.slave.set_string(vrs, [str(values[s]) for s in slots])

    def read_outputs(self, t: float) -> None:
        values = self._read()
        reals = values if self._out.only_real else [values[s] for s in self._real_out_slots]
        if not math.isfinite(sum(reals)):       # cheap test first; the sum may overflow
            for i, v in enumerate(values):
                if isinstance(v, float) and not math.isfinite(v):
                    raise ModelError(f"{self.name}.{self.out_names[i]} = {v} at t = {t:.6g} s "
                                     "(first non-finite output)")
        self.out_prev, self.out_values = self.out_values, values
