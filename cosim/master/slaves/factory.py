"""The one factory of slaves: the in-process slave an FMU needs (FMI 2.0 or 3.0, co-simulation
or Model Exchange), or the isolated one that runs it in a worker process."""
from __future__ import annotations

from .fmi2 import Fmi2Slave
from .fmi3 import Fmi3Slave
from .model_exchange import ModelExchangeSlave
from cosim.master.model.info import ModelInfo
from .isolated import DEFAULT_TIMEOUT_S, IsolatedSlave


def make_slave(info: ModelInfo, instance_name: str):
    """The in-process slave an FMU needs: FMI 2.0 or 3.0, co-simulation or Model Exchange."""
    if info.model_exchange:
        return ModelExchangeSlave(info, instance_name)
    if info.fmi3:
        return Fmi3Slave(info, instance_name)
    return Fmi2Slave(info, instance_name)


def built_by_us(info: ModelInfo) -> bool:
    """Our native or PythonFMU FMUs: the ones ``isolate="auto"`` trusts in-process (every
    other FMU is a supplier's: its crash must not cost the run)."""
    return info.generation_tool.startswith("buscosim") or info.made_by_pythonfmu


def worker_confinement(settings, info: ModelInfo):
    """The sandbox of an isolated FMU's worker (None: not confined) by ``settings``: a
    supplier's FMU under auto, every FMU under on. It reads the FMU file, Python and the
    compiled helpers, and writes only its scratch TMPDIR (it extracts the FMU there)."""
    from cosim.master import sandbox
    from cosim.master.clib import cache_dir
    if settings is None:
        return None
    confine, _ = sandbox.decide(sandbox.mode_of(settings), not built_by_us(info))
    if not confine:
        return None
    return sandbox.Confinement(sandbox.resolve(settings, [str(info.path), cache_dir()], []))


def slave_factory(isolate: str = "never", timeout_s: float | None = None, sandbox=None):
    """``(info, name) -> slave``: in-process, or out-of-process per ``isolate``.

    ``always`` / ``never``; ``auto`` isolates FMUs we did not build (neither our native nor
    PythonFMU FMUs) — a supplier's crash must not cost the run — unless this process is a
    supervised run's own (:mod:`cosim.master.supervision.supervisor`): then the process is the
    isolation, and every FMU runs in it (on the stepping core). ``sandbox``: the settings
    that confine each worker (:func:`worker_confinement`).
    """
    from cosim.master.arena import supervised

    def make(info, name):
        if isolate == "always" or (isolate == "auto" and not built_by_us(info)
                                    and not supervised()):
            return IsolatedSlave(info, name, timeout_s if timeout_s is not None
                               else DEFAULT_TIMEOUT_S, worker_confinement(sandbox, info))
        return make_slave(info, name)
    return make
