"""The comparison of joint FMUs (valve designs, suppliers) over loads and speeds.

``study`` runs it (:func:`run_compare`), ``cases`` holds what a comparison is (its joints,
loads and speeds; the joint and the outcome words are the study kernel's), ``tasks`` its cases on the engine, ``report`` and ``post`` the
report and its post-critical section.
"""
from .study import COLUMNS, compare_tasks, run_compare

__all__ = ["COLUMNS", "compare_tasks", "run_compare"]
