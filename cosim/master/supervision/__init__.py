"""The supervision room: a run's process watched and its end made good.

- :mod:`.supervisor`: the whole run in a supervised child (``run_in_child``: start, watch;
  a :class:`ChildEnd` says how it ended and which FMU call it died in), its sandbox
  (``confinement_for``), the warm-up a process forking many children does once;
- :mod:`.crash_guard` (and ``crash_guard.c``): a run in the master's own process guarded — a
  fatal signal becomes the finisher;
- :mod:`.dead_run`: finish the partial pair a dead run's process left (the rows the arena
  holds, the sidecar saying how it ended).

The memory the child shares with its parent is the post-mortem arena
(:mod:`cosim.master.arena`): the slaves' call records, the core's run record and rows and
the CSV's column plan are written through its functions (its byte layout is its own). It
stays a base module, below this room, because the slaves, the core and the CSV stream —
rooms this one imports — write into it; this room makes it, shares it and reads it.
"""
