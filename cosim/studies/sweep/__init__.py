"""Sweeps of a sweep file's points on the engine (local forked workers or a Dask cluster by address).

``study`` runs them (:func:`run_sweep`), ``file`` reads and checks the sweep file,
``results`` writes ``results.csv``/``.json`` and the plot from the point files.
"""
from .study import Engine, run_sweep, sweep_tasks

__all__ = ["Engine", "run_sweep", "sweep_tasks"]
