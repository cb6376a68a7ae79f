"""The supervisor of a run's child process (supervision/supervisor.py): a child that ignores
the SIGTERM its parent passes on is killed after the grace and marked killed by us, so the
run ends 'interrupted' (exit 130), not 'failed' (issue 46: the interrupt tests only had
children that die on SIGTERM)."""
import os
import signal
import threading
import time

from cosim.master.supervision import supervisor


def _stubborn_child(ready_w: int) -> int:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    os.write(ready_w, b"r")
    while True:                             # ends only by SIGKILL
        time.sleep(0.05)


def test_a_child_that_ignores_sigterm_is_killed_after_the_grace_and_marked(monkeypatch):
    monkeypatch.setattr(supervisor, "KILL_GRACE_S", 0.5)
    ready_r, ready_w = os.pipe()

    main = threading.main_thread().ident

    ended = threading.Event()

    def interrupt_when_ready():
        os.read(ready_r, 1)                  # the child has its SIGTERM ignored
        # Ctrl-C at the parent, in its wait, to the main thread, until the run has ended: a
        # KeyboardInterrupt that lands in a __del__ or weakref callback is swallowed by the
        # interpreter (the CLI's handler notes the request for that; this test's raises
        # only), and the parent then waited for ever -- seen twice in the suite
        while not ended.wait(0.5 if sent else 0.0):
            signal.pthread_kill(main, signal.SIGINT)
            sent.append(1)
    sent: list = []

    def on_sigint(signum, frame):
        if not ended.is_set():               # (one sent as the run ended: nothing to stop)
            raise KeyboardInterrupt
    old = signal.signal(signal.SIGINT, on_sigint)
    watcher = threading.Thread(target=interrupt_when_ready, daemon=True)
    watcher.start()
    try:
        end = supervisor.run_in_child(lambda: _stubborn_child(ready_w), [], 0.0, 1e-3)
    finally:
        ended.set()
        os.close(ready_w)                    # a watcher still reading gets end of file
        watcher.join()
        signal.signal(signal.SIGINT, old)
        os.close(ready_r)
    assert end.signal == signal.SIGKILL and end.exit_code is None
    assert end.killed_by_us                   # what makes the run 'interrupted', exit 130


def test_the_cli_calls_a_child_killed_by_us_interrupted_exit_130(tmp_path, fmu_dir, monkeypatch):
    """finish_dead_run's words for such a child: status interrupted, exit 130, the trace of
    the rows it left kept (here: none written yet, so no pair)."""
    from cosim.master.execution.interrupt import clear_stop_request
    from cosim.bus.run import RunOptions
    from cosim.bus.system import default_system
    from cosim.cli.common import EXIT_INTERRUPTED
    from cosim.cli.dead_run import finish_dead_run
    from cosim.master import System
    spec, _ = default_system(RunOptions(joint_fmu=str(fmu_dir / "joint_A.fmu"),
                                        vehicle_fmu=str(fmu_dir / "vehicle.fmu")))
    end = supervisor.ChildEnd(os.getpid() + 1_000_000, None, signal.SIGKILL, None,
                              killed_by_us=True, arena=None)
    try:
        assert finish_dead_run(end, tmp_path / "r.csv", System(spec)) == EXIT_INTERRUPTED
    finally:
        clear_stop_request()                # it asks this process to stop, as the CLI's


def test_a_dead_childs_words_are_one_rule_for_every_caller():
    """`ChildEnd.verdict`: the status and reason `run`, the API, a study's case and a
    sandboxed command all say (they composed them in four places, in four wordings)."""
    from cosim.master.supervision.supervisor import ChildEnd
    call = "joint (kv.fmu): fmi2DoStep(t = 2 s, h = 0.001 s)"
    assert ChildEnd(1, None, signal.SIGSEGV, call).verdict() == (
        "failed", "joint (kv.fmu): the FMU crashed with signal 11 (SIGSEGV) in "
                  "fmi2DoStep(t = 2 s, h = 0.001 s); the run's process is gone")
    assert ChildEnd(1, None, signal.SIGABRT).verdict("the case's process", "",
                                                     "joint: kv.fmu") == (
        "failed", "the case's process died by signal 6 (SIGABRT) outside any FMU call "
                  "(joint: kv.fmu); the case's process is gone")
    assert ChildEnd(1, 7, None).verdict() == ("failed", "the run's process ended with exit "
                                                        "code 7")
    status, reason = ChildEnd(1, None, signal.SIGKILL, killed_by_us=True).verdict()
    assert status == "interrupted" and "did not end in time after the signal" in reason
