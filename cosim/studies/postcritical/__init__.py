"""The post-critical study of a joint: Hopf kind, limit cycles and the safe gust per speed.

``study`` runs it (:func:`run_postcritical`) and holds its engine tasks, ``report`` writes
its tables, figures and report, ``words`` the report's sentences.
"""
from .study import GRID, PostcriticalStudy, fold_task, hopf_of, run_postcritical, speed_task, \
    speed_task_for

__all__ = ["GRID", "PostcriticalStudy", "fold_task", "hopf_of", "run_postcritical",
           "speed_task", "speed_task_for"]
