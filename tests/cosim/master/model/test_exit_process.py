"""exit_process(teardown=False), the end of every finished command: what a normal exit runs
first still runs — the other threads are joined, the atexit functions run (our temporary
folders), stdout is flushed — and the exit code is the one given."""
import os
import subprocess
import sys
import textwrap


def test_an_exit_without_teardown_keeps_what_a_normal_exit_does(tmp_path):
    script = textwrap.dedent(f"""
        import atexit, pathlib, sys, tempfile, threading, time
        from cosim.master import exit_process
        out = pathlib.Path({str(tmp_path)!r})
        atexit.register(lambda: (out / "atexit").write_text("ran"))
        kept = tempfile.TemporaryDirectory(dir=out)      # removed by its finalizer at exit
        (out / "folder").write_text(kept.name)
        def late():
            time.sleep(0.3)
            (out / "thread").write_text("done")
        threading.Thread(target=late).start()
        sys.stdout.write("buffered, no newline")
        exit_process(5, teardown=False)
        (out / "after").write_text("must not run")
    """)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert r.returncode == 5, r.stderr
    assert r.stdout == "buffered, no newline"
    assert (tmp_path / "atexit").read_text() == "ran"
    assert (tmp_path / "thread").read_text() == "done"
    assert not (tmp_path / "after").exists()
    folder = (tmp_path / "folder").read_text()
    assert not os.path.exists(folder)


def test_an_exit_without_teardown_shuts_a_process_pool_left_running_down(tmp_path):
    """An interrupted command can leave a ProcessPoolExecutor that was never shut down (its
    ``with`` block left by the KeyboardInterrupt): the exit tells it to shut down, as the
    interpreter's own does, instead of joining its threads for ever (paper-manoeuvres hung
    so after an interrupt). The 120 s limit only keeps a hang from blocking the suite."""
    script = textwrap.dedent("""
        from concurrent.futures import ProcessPoolExecutor
        from cosim.master import exit_process
        pool = ProcessPoolExecutor(2)
        print(pool.submit(pow, 2, 10).result(), flush=True)
        exit_process(3, teardown=False)
    """)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 3, r.stderr
    assert r.stdout.split() == ["1024"]
