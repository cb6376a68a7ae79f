"""What a run under the crash guard (``--isolate never``) becomes when an FMU crashes it.

``python -m cosim.cli.crash_finish STATE SIGNAL``, started by the guard's execve in the
crashed process itself (same process id, streams and parent): the FMU call it died in is
read from the run's arena, the partial pair finished as ``failed`` (the plot drawn from it),
the reason said as after a supervised run's death, the process's extracted FMUs removed;
exit 3.
"""
from __future__ import annotations

import os
import sys


def main(argv: list[str]) -> int:
    from ..master import remove_extractions
    from ..master.process import ChildEnd, call_in_arena, crash_state
    from .dead_run import finish_dead_run
    try:
        state, arena = crash_state(argv[0])
        system = state["system"]
        exp = system.spec.experiment
        named = list(system.infos.items())
        end = ChildEnd(os.getpid(), None, int(argv[1]),
                       call_in_arena(arena, named, exp.start_s, exp.step_s), arena=arena)
        return finish_dead_run(end, state["out"], system, state["plot"],
                               "caught by the crash guard (--isolate never), the FMU not "
                               "called again")
    finally:
        remove_extractions(os.getpid())


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
