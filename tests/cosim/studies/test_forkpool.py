"""The studies' local workers (cosim/studies/forkpool.py) and figures drawn aside
(cosim/studies/aside.py): results complete and each the item's own (the truth: the same
function called here), a worker that dies fails its item only and is replaced, an
exception is the item's error, and nothing outlives the pool."""
import os
import signal

import pytest

from cosim.master import OutputError, running
from cosim.studies.aside import Aside
from cosim.studies.forkpool import ForkPool


def _work(item):
    if item == "crash":                 # as an FMU's segfault (pytest's dump of it: off)
        import faulthandler
        faulthandler.disable()
        os.kill(os.getpid(), signal.SIGSEGV)
    if item == "raise":
        raise ValueError("a bad item")
    return item * item, os.getpid()


def test_every_item_is_done_once_and_a_death_costs_its_item_only():
    items = list(range(12)) + ["crash", "raise"] + list(range(12, 20))
    with ForkPool(_work, 2) as pool:
        seen = dict(pool.run(items))
        pids = {value[1] for kind, value in seen.values() if kind == "ok"}
        again = dict(pool.run([3, 4, 5, 6]))      # a second round, the replacement too
    assert sorted(k for k in seen if k not in ("crash", "raise")) == list(range(20))
    assert all(seen[i] == ("ok", (i * i, seen[i][1][1])) for i in range(20))
    assert seen["crash"] == ("died", "the worker process died (SIGSEGV): an FMU crashed it")
    assert seen["raise"] == ("error", "ValueError: a bad item")
    assert os.getpid() not in pids and 2 <= len(pids) <= 3   # 3: the replacement worked too
    assert all(again[i] == ("ok", (i * i, again[i][1][1])) for i in (3, 4, 5, 6))
    ended = pids | {v[1] for _, v in again.values()}
    assert not [p for p in ended if running(p)]            # closed: every worker ended


def test_a_generator_left_early_ends_the_busy_workers():
    import multiprocessing
    pool = ForkPool(_work, 2)
    run = pool.run(range(10))
    first, _ = next(run)
    workers = [p for p in multiprocessing.active_children() if p.name == "buscosim worker"]
    run.close()                                   # e.g. Ctrl-C in the study's loop
    pool.close()
    assert first in range(10) and len(workers) == 2
    assert not [p for p in workers if p.is_alive()]


def _png(path):
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(1, 1))
    fig.savefig(path)
    plt.close(fig)


def _broken():
    raise RuntimeError("no such font")


def test_figures_drawn_aside_are_written_and_a_failure_is_named(tmp_path):
    with Aside() as aside:
        aside.draw(lambda: _png(tmp_path / "a.png"), "a.png")
    assert (tmp_path / "a.png").read_bytes().startswith(b"\x89PNG")
    with pytest.raises(OutputError, match=r"cannot draw b\.png: RuntimeError: no such font"):
        with Aside() as aside:
            aside.draw(_broken, "b.png")
            aside.draw(lambda: _png(tmp_path / "c.png"), "c.png")
    assert (tmp_path / "c.png").is_file()         # the others are drawn still


def test_a_value_computed_aside_comes_back_and_its_failure_is_named():
    with Aside() as aside:
        aside.compute(lambda: sum(i * i for i in range(10)), "squares")
        aside.compute(_broken, "broken")
        assert aside.result("squares") == 285          # the truth: the same sum, here
        with pytest.raises(OutputError, match="cannot make broken: RuntimeError"):
            aside.result("broken")


_FREED_RSS = """
import ctypes, sys
import numpy as np
if sys.argv[1] == "keep":
    from cosim.studies.forkpool import keep_freed_memory
    keep_freed_memory()
def rss_pages():
    return int(open("/proc/self/statm").read().split()[1])
for _ in range(3):                 # a case's arrays, freed at its end
    a = np.ones(8 << 20)           # 64 MB
    del a
print(rss_pages())
"""


@pytest.mark.skipif(not os.path.exists("/proc/self/statm") or os.uname().sysname != "Linux",
                    reason="glibc on Linux")
def test_a_worker_keeps_freed_case_memory_for_the_next_case():
    """glibc's malloc maps an array of 64 MB fresh and unmaps it when freed; a worker keeps
    it (the next case's pages are not faulted in again): the process's resident memory
    after the arrays are freed holds them in the worker, not without the call."""
    import subprocess
    import sys
    rss = {how: int(subprocess.run([sys.executable, "-c", _FREED_RSS, how], check=True,
                                   capture_output=True, text=True).stdout)
           for how in ("keep", "default")}
    pages_64mb = (64 << 20) // os.sysconf("SC_PAGE_SIZE")
    assert rss["keep"] - rss["default"] > 0.9 * pages_64mb


def test_a_fork_waits_for_the_imports_made_beside_the_cases():
    """load_soon's thread imports matplotlib while a study's cases run; a fork meanwhile (a
    worker replaced) waits for it, so the child has the modules whole, and so does the
    report (loaded). In a fresh interpreter: this one has matplotlib already."""
    import subprocess
    import sys
    code = """if True:
        import os, sys
        from cosim.studies.aside import load_soon, loaded
        assert "matplotlib.pyplot" not in sys.modules
        load_soon("markdown")
        pid = os.fork()                          # at once: the thread is still importing
        if pid == 0:
            ok = "matplotlib.pyplot" in sys.modules and "markdown" in sys.modules
            os._exit(0 if ok else 7)
        _, status = os.waitpid(pid, 0)
        loaded()
        print(os.waitstatus_to_exitcode(status), "matplotlib.pyplot" in sys.modules)
    """
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["0", "True"]


def test_the_first_finished_case_starts_the_imports():
    """The study's progress is passed on (or there is none), and the loading has begun."""
    from cosim.studies import aside
    calls = []
    aside.load_at_first(lambda *a: calls.append(a), "json")(1, 10, 0)
    aside.load_at_first(None, "json")(2, 10, 0)
    aside.loaded()
    assert calls == [(1, 10, 0)] and aside._LOADING


def _mark(path):
    from pathlib import Path
    Path(path).write_text("started")
    return path


def test_a_freed_worker_has_its_next_item_while_the_caller_handles_the_last(tmp_path):
    """One worker, two items: the second starts while the caller still holds the first's
    outcome (a study writes its record then), not after."""
    import time
    first, second = tmp_path / "1", tmp_path / "2"
    with ForkPool(_mark, 1) as pool:
        for item, (kind, value) in pool.run([str(first), str(second)]):
            if item == str(first):
                waited = 0.0
                while not second.exists() and waited < 120:   # a guard, not a measure
                    time.sleep(0.01)
                    waited += 0.01
                assert second.exists(), "the second item waited for the caller"


def _signals(_item):
    return signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)


def _raise_interrupt(signum, frame):        # as the command line's handler does
    raise KeyboardInterrupt


def test_a_signal_to_the_studys_group_is_the_studys():
    """Ctrl-C or a TERM to the whole process group (timeout, a job scheduler) reaches the
    workers and the figures' processes too: they ignore both (the study ends them), instead
    of the command line's inherited handler raising KeyboardInterrupt with a traceback."""
    old = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        with ForkPool(_signals, 1) as pool:
            (_, (kind, got)), = pool.run([0])
        with Aside() as aside:
            aside.compute(lambda: _signals(0), "signals")
            drawn = aside.result("signals")
    finally:
        signal.signal(signal.SIGTERM, old)
    assert kind == "ok" and got == (signal.SIG_IGN, signal.SIG_IGN)
    assert drawn == (signal.SIG_IGN, signal.SIG_IGN)
