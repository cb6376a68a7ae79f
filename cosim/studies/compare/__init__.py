"""The comparison of joint FMUs (valve designs, suppliers) over loads and speeds.

``study`` runs it (:func:`run_compare`), ``cases`` holds what a comparison is (joints,
loads, speeds, outcomes), ``tasks`` its cases on the engine, ``report`` and ``post`` the
report and its post-critical section.
"""
from .study import COLUMNS, compare_tasks, map_rows, run_compare

__all__ = ["COLUMNS", "compare_tasks", "map_rows", "run_compare"]
