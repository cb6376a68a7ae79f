"""A signal after a run has stepped, while it is judged: the command still writes the run's
trace and sidecar whole (the verdict in it), then ends with 130; nothing partial is left.
Before, the signal raised at once there (no run was stepping) and left the partial pair."""
import json
import signal

from cosim.analysis import verdict_run

from ..util import cli_here


def test_a_signal_while_the_run_is_judged_loses_nothing(fmu_dir, tmp_path, monkeypatch,
                                                        capsys):
    judge = verdict_run.judge

    def judged_under_a_signal(outcome, opts):
        signal.raise_signal(signal.SIGINT)           # as a Ctrl-C at this instant
        return judge(outcome, opts)
    monkeypatch.setattr(verdict_run, "judge", judged_under_a_signal)
    out = tmp_path / "e.csv"
    r = cli_here(capsys, "run", "--joint", fmu_dir / "joint_linear.fmu", "--param",
                 "joint.c_nms_per_rad=5000", "--param", "joint.k_nm_per_rad=20000",
                 "--vehicle", fmu_dir / "vehicle.fmu", "--stop-time", 8, "--out", out)
    assert r.returncode == 130
    assert sorted(p.name for p in tmp_path.iterdir()) == ["e.csv", "e.json"]
    side = json.loads((tmp_path / "e.json").read_text())
    assert side["status"] == "ok"
    assert side["verdict"]["word"] in ("stable", "unstable", "undetermined")
