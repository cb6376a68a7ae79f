"""buscosim: co-simulation master, linearization and stability analysis of articulated buses.

Layers (an arrow: may import): ``cosim.cli`` → ``cosim.studies`` → ``cosim.analysis`` →
``cosim.bus`` → ``cosim.master`` (a general FMI 2.0 master that knows no bus).
The public functions are loaded on first use, so ``import cosim.master`` stays light::

    import cosim
    run = cosim.run_bus(joint_fmu="fmus/joint_B.fmu", stop_s=20.0, csv_path="b.csv")
"""
from ._version import __version__

_API = ("run_system_file", "run_bus", "critical_speed", "stability_map", "linearize_joint",
        "compare_joints", "RunOptions", "MapRequest")

__all__ = ["__version__", *_API]


def __getattr__(name):
    if name in _API:
        from . import api
        return getattr(api, name)
    raise AttributeError(f"module 'cosim' has no attribute {name!r}")
