"""Unsafe or unsupported FMU archives are refused with a typed error naming file and reason."""
import stat
import zipfile
from pathlib import Path

import pytest

from cosim.master.model import archive as fmu_mod
from cosim.master.errors import FmuFileError, UnsupportedFmuError
from cosim.master.model.info import load_model_info
from cosim.master.procstat import running

from ...util import DATA


def _md(fmi="2.0", cs=True, me=False, doctype=False):
    head = '<!DOCTYPE x [<!ENTITY a "b">]>\n' if doctype else ""
    cs_el = '<CoSimulation modelIdentifier="kv_joint"/>' if cs else ""
    me_el = '<ModelExchange modelIdentifier="kv_joint"/>' if me else ""
    return (f'<?xml version="1.0"?>\n{head}<fmiModelDescription fmiVersion="{fmi}" modelName="m" '
            f'guid="g" {"instantiationToken" if fmi.startswith("3") else "x"}="g">{cs_el}{me_el}'
            '<ModelVariables/><ModelStructure/></fmiModelDescription>')


def _fmu(path, entries, symlink=None):
    with zipfile.ZipFile(path, "w") as zf:
        for name, data in entries:
            zf.writestr(name, data)
        if symlink:
            info = zipfile.ZipInfo(symlink)
            info.external_attr = (stat.S_IFLNK | 0o777) << 16
            zf.writestr(info, "/etc/passwd")
    return path


GOOD = [("modelDescription.xml", _md()), ("binaries/linux64/kv_joint.so", b"\x7fELF")]


@pytest.mark.parametrize("entry, reason", [
    ("/abs/file", "absolute path"), ("resources/../../evil", "contains '..'"),
    ("resources\\win", "backslash"), ("C:/x", "':'"), ("res/nulXx", "NUL")])
def test_bad_entry_names(tmp_path, entry, reason):
    p = _fmu(tmp_path / "bad.fmu", GOOD + [(entry, b"x")])
    if "nulX" in entry:      # zipfile cannot write a NUL: patch it into both headers
        p.write_bytes(p.read_bytes().replace(b"nulXx", b"nul\x00x"))
    with pytest.raises(FmuFileError) as exc:
        load_model_info(p)
    assert "bad.fmu" in str(exc.value) and reason in str(exc.value)


def test_duplicates_and_symlinks(tmp_path):
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # zipfile warns about the duplicate name
        p = _fmu(tmp_path / "dup.fmu", GOOD + [("resources/a", b"1"), ("resources/a", b"2")],
                 symlink="resources/link")
    with pytest.raises(FmuFileError) as exc:
        load_model_info(p)
    assert "duplicate entry 'resources/a'" in str(exc.value)
    assert "symbolic link" in str(exc.value)


def test_size_count_and_ratio_limits(tmp_path, monkeypatch):
    p = _fmu(tmp_path / "bomb.fmu", GOOD)
    with zipfile.ZipFile(p, "a", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("resources/zeros", b"\0" * (4 << 20))
    with pytest.raises(FmuFileError, match="compression ratio"):
        load_model_info(p)
    monkeypatch.setattr(fmu_mod, "MAX_ENTRIES", 2)
    monkeypatch.setattr(fmu_mod, "MAX_TOTAL_BYTES", 1000)
    with pytest.raises(FmuFileError) as exc:
        load_model_info(p)
    assert "entries exceed" in str(exc.value) and "uncompressed size" in str(exc.value)


def test_doctype_entity_refused(tmp_path):
    p = _fmu(tmp_path / "xxe.fmu", [("modelDescription.xml", _md(doctype=True))] + GOOD[1:])
    with pytest.raises(FmuFileError, match="DOCTYPE/ENTITY"):
        load_model_info(p)


def test_not_a_zip_and_missing(tmp_path):
    (tmp_path / "junk.fmu").write_bytes(b"not a zip")
    with pytest.raises(FmuFileError, match="not a readable zip"):
        load_model_info(tmp_path / "junk.fmu")
    with pytest.raises(FmuFileError, match="no such FMU"):
        load_model_info(tmp_path / "absent.fmu")


@pytest.mark.parametrize("kwargs, reason", [
    ({"fmi": "1.0"}, "FMI version 1.0 (FMI 2.0 and 3.0 are supported)"),
    ({"fmi": "3.0"}, "no binaries/x86_64-linux/kv_joint.so"),      # FMI 3.0's platform folder
    ({"cs": False, "me": False}, "neither Co-Simulation nor Model Exchange"),
])
def test_unsupported_kinds(tmp_path, kwargs, reason):
    import re
    p = _fmu(tmp_path / "kind.fmu", [("modelDescription.xml", _md(**kwargs))] + GOOD[1:])
    with pytest.raises(UnsupportedFmuError, match=re.escape(reason)):
        load_model_info(p)


def test_no_linux_binary(tmp_path):
    xml = (DATA / "kv_joint.xml").read_text()
    p = _fmu(tmp_path / "win.fmu", [("modelDescription.xml", xml),
                                    ("binaries/win64/kv_joint.dll", b"MZ")])
    with pytest.raises(UnsupportedFmuError, match="no binaries/linux64/kv_joint.so"):
        load_model_info(p)


def test_invalid_model_description_lists_problems(tmp_path):
    xml = (DATA / "kv_joint.xml").read_text().replace('<InitialUnknowns><Unknown index="3"/></InitialUnknowns>', "")
    p = _fmu(tmp_path / "noinit.fmu", [("modelDescription.xml", xml),
                                       ("binaries/linux64/kv_joint.so", b"\x7fELF")])
    with pytest.raises(FmuFileError, match="InitialUnknowns"):
        load_model_info(p)


def test_the_extractions_of_a_killed_process_are_removed_even_before_it_is_reaped(
        tmp_path, monkeypatch):
    """A killed worker not yet reaped by its parent is a zombie: it has ended and will never
    remove its extracted FMUs, so the next process to extract one removes them; a running
    process's folders stay."""
    import os
    import signal
    import tempfile
    import time
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    pid = os.fork()
    if pid == 0:                       # the child waits to be killed
        time.sleep(60)         # deliberate: the forked child waits to be killed
        os._exit(0)
    try:
        os.kill(pid, signal.SIGKILL)
        deadline = time.monotonic() + 10
        while running(pid) and time.monotonic() < deadline:   # dies, stays unreaped
            time.sleep(0.01)
        assert Path(f"/proc/{pid}").exists() and not running(pid)
        (tmp_path / f"buscosim_fmu_{pid}_abc").mkdir()
        (tmp_path / f"buscosim_fmu_{os.getppid()}_def").mkdir()      # a running process
        fmu_mod._remove_stale_extractions()
        assert sorted(p.name for p in tmp_path.iterdir()) == [f"buscosim_fmu_{os.getppid()}_def"]
    finally:
        os.waitpid(pid, 0)
