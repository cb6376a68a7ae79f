"""cosim.master.procstat: the one reader of /proc/<pid>/stat."""
import os
import subprocess
import sys

from cosim.master.procstat import running, start_ticks

_NAMED = ("import sys; open('/proc/self/comm', 'w').write('a) b (c'); "
          "print('named', flush=True); sys.stdin.read()")


def test_a_command_name_with_spaces_and_parentheses_is_read_past():
    # the state and start time come after the name's last ')'
    child = subprocess.Popen([sys.executable, "-c", _NAMED], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline() == "named\n"            # readiness: renamed
        assert open(f"/proc/{child.pid}/comm").read() == "a) b (c\n"
        assert running(child.pid)
        ticks = start_ticks(child.pid)
        assert ticks is not None and int(ticks) >= int(start_ticks(os.getpid()))
    finally:
        child.communicate("")
    assert not running(child.pid) and start_ticks(child.pid) is None    # reaped: gone
