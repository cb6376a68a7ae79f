"""The CSV stream's partial pair (issue 36): its sidecar is replaced whole at every sync.

A reader (or a kill) at any moment must see either the previous partial sidecar or the
next, never a truncated one: each sync writes a new file and renames it over the old, so
two consecutive sidecars are two inodes, each a complete JSON that names the rows on disk
and their sha256. Mock FMUs: the run is the Python loop, a sync at every recorder flush.
"""
import hashlib
import json
import os

from cosim.master.execution.execution import Execution
from cosim.master.results.csv_stream import CsvStream
from cosim.master.system.spec import Connection, Experiment, System, SystemSpec

from ...mock import MockSlave, counter_model, make_info, sink_model

SRC = make_info("src", outputs=("y",), no_feedthrough=("y",))
SINK = make_info("sink", inputs=("u",), outputs=("seen",))


def test_every_partial_sidecar_is_a_new_complete_file_naming_the_bytes_on_disk(
        tmp_path, monkeypatch):
    seen = []
    original = CsvStream._sync

    def spy(self):
        original(self)
        data = self.tmp.read_bytes()
        meta = json.loads(self.side.read_text())          # complete JSON, or this raises
        seen.append((os.stat(self.side).st_ino, meta, data))
    monkeypatch.setattr(CsvStream, "_sync", spy)
    spec = SystemSpec({"src": ("src.fmu", {}), "sink": ("sink.fmu", {})},
                      (Connection("src.y", "sink.u"),), Experiment(0.0, 20.0, 1e-3))
    system = System(spec, infos={"src": SRC, "sink": SINK})
    models = {"src": counter_model, "sink": sink_model}
    stream = CsvStream(tmp_path / "r.csv")
    result = Execution(system, observers=[stream],
                       slave_factory=lambda info, name: MockSlave(info, name, models[name])
                       ).run()
    assert result.status == "ok"
    assert len(seen) >= 3, "expected a sync at the header and at several flushes"
    inodes = [ino for ino, _, _ in seen]
    assert all(a != b for a, b in zip(inodes, inodes[1:])), "a sidecar rewritten in place"
    rows = [meta["rows"] for _, meta, _ in seen]
    assert rows == sorted(rows) and rows[-1] > 0
    for _, meta, data in seen:
        assert meta["status"] == "unfinished" and len(data) >= meta["csv_bytes"]
        assert hashlib.sha256(data[:meta["csv_bytes"]]).hexdigest() == meta["csv_sha256"]
    stream.finish()
    stream.discard()
