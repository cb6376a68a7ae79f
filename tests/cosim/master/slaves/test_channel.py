"""The shared-memory channel of per-call isolated FMUs (slaves/channel.py): the same outputs
and the same failure words as the pickled pipes, the log lines an FMU prints, the channel
really used.

Each case drives kv_joint alone (its inputs a ramp) three ways — in this process, isolated
through the channel, isolated on the pipes only (the channel's helper made unavailable) —
and compares what they return exactly (rtol = atol = 0: the same FMU code on the same
inputs).
"""
import math

import pytest

from cosim.master import ModelError, load_model_info
from cosim.master.slaves import channel
from cosim.master.slaves.factory import make_slave
from cosim.master.slaves.isolated import IsolatedSlave

N_STEPS = 300


def _drive(slave, info, params: dict):
    for name, value in params.items():
        slave.set_real([info.variables[name].ref], [value])
    slave.setup(0.0, None, None)
    slave.enter_initialization()
    slave.exit_initialization()
    write = slave.real_writer([info.variables["phi"].ref, info.variables["phidot"].ref])
    read = slave.real_reader([info.variables["Mz"].ref])
    step = slave.stepper()
    out = []
    try:
        for k in range(N_STEPS):
            write([math.sin(0.01 * k), math.cos(0.01 * k)])
            status = step(k * 1e-3, 1e-3)
            out.append((status, read()))
    except ModelError as exc:
        out.append(("error", str(exc)))
    return out


def _three_ways(kv_fmu, monkeypatch, params):
    info = load_model_info(str(kv_fmu))
    inproc = make_slave(info, "j")
    try:
        ref = _drive(inproc, info, params)
    finally:
        inproc.close()
    got = {}
    for way in ("channel", "pipes"):
        if way == "pipes":
            monkeypatch.setattr(channel, "library", lambda: "made unavailable by the test")
        slave = IsolatedSlave(info, "j", 60.0)
        try:
            assert (slave._ch is not None) == (way == "channel")
            got[way] = _drive(slave, info, params)
            if way == "channel":
                assert slave._ch.request >= len(got[way])   # every step rang the channel
        finally:
            slave.close()                 # drains the rest of what the worker printed
        got[way + "_log"] = list(slave.log)
    return ref, got


def test_the_channel_returns_what_the_fmu_in_this_process_returns(kv_fmu, monkeypatch):
    ref, got = _three_ways(kv_fmu, monkeypatch, {"c": 5e3, "k": 2e4})
    assert len(ref) == N_STEPS and all(status == "ok" for status, _ in ref)
    assert got["channel"] == ref and got["pipes"] == ref


def test_a_failing_step_says_the_same_through_the_channel_and_the_pipes(kv_fmu, monkeypatch):
    """fail_at_s: the step's reply is not plain, so it comes on the pipe with the FMU's log
    lines: the same steps before it and the same ModelError text."""
    ref, got = _three_ways(kv_fmu, monkeypatch, {"c": 5e3, "k": 2e4, "fail_at_s": 0.1})
    assert got["channel"] == got["pipes"]
    last = got["channel"][-1]
    assert last[0] == "error" or last[0] in ("discard", "terminate"), last
    assert len(got["channel"]) <= 102
    assert got["channel_log"] == got["pipes_log"]


def test_what_an_fmu_prints_every_step_reaches_its_log(kv_fmu, monkeypatch):
    """print_per_step: every step prints a line on stdout; through the channel the steps stay
    plain (the lines are the worker's stdout, drained by the master), and the log ends with
    the same last line as on the pipes once the worker is closed (C's stdout buffer)."""
    ref, got = _three_ways(kv_fmu, monkeypatch, {"c": 5e3, "k": 2e4, "print_per_step": 1})
    assert got["channel"] == ref == got["pipes"]
    printed = [e for e in got["channel_log"] if e.startswith("[stdout]")]
    assert printed and printed[-1] == [e for e in got["pipes_log"] if e.startswith("[stdout]")][-1]
