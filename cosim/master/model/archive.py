"""Safe FMU archives: checks done before fmpy reads anything.

Entry names (absolute, ``..``, ``\\``, ``:``, NUL), duplicates, symlinks, entry
count, total size and compression ratio; a model description may not contain a
DOCTYPE or ENTITY declaration.
"""
from __future__ import annotations

import atexit
import stat
import tempfile
import zipfile
import zlib
from pathlib import Path, PurePosixPath

from cosim.master.model import pythonfmu_rules as pythonfmu
from cosim.master.errors import FmuFileError
from cosim.master.procstat import running

MAX_ENTRIES = 20_000
MAX_TOTAL_BYTES = 1 << 30
MAX_RATIO = 200.0


def _entry_problems(info: zipfile.ZipInfo) -> list[str]:
    name = info.filename
    out = []
    if "\x00" in info.orig_filename:      # zipfile truncates filename at NUL; orig keeps it
        out.append(f"entry {info.orig_filename!r} contains a NUL character")
    if "\\" in name:
        out.append(f"entry {name!r} contains a backslash")
    if ":" in name:
        out.append(f"entry {name!r} contains ':' (drive letter or stream)")
    if name.startswith("/") or PurePosixPath(name).is_absolute():
        out.append(f"entry {name!r} is an absolute path")
    if ".." in PurePosixPath(name).parts:
        out.append(f"entry {name!r} contains '..'")
    if stat.S_ISLNK(info.external_attr >> 16):
        out.append(f"entry {name!r} is a symbolic link")
    return out


def check_archive(path) -> list[zipfile.ZipInfo]:
    """Check the FMU archive; raise :class:`FmuFileError` listing every problem."""
    path = Path(path)
    if not path.is_file():
        raise FmuFileError(f"{path}: no such FMU file")
    try:
        with zipfile.ZipFile(path) as zf:
            infos = zf.infolist()
    except (zipfile.BadZipFile, OSError) as exc:
        raise FmuFileError(f"{path}: not a readable zip archive ({exc})") from None
    problems = []
    if len(infos) > MAX_ENTRIES:
        problems.append(f"{len(infos)} entries exceed the limit of {MAX_ENTRIES}")
    seen = set()
    total = 0
    for info in infos:
        problems.extend(_entry_problems(info))
        if info.filename in seen:
            problems.append(f"duplicate entry {info.filename!r}")
        seen.add(info.filename)
        total += info.file_size
        if info.compress_size and info.file_size / info.compress_size > MAX_RATIO \
                and info.file_size > 1 << 20:
            problems.append(f"entry {info.filename!r} has a compression ratio of "
                            f"{info.file_size / info.compress_size:.0f} (limit {MAX_RATIO:.0f})")
    if total > MAX_TOTAL_BYTES:
        problems.append(f"uncompressed size {total} B exceeds the limit of {MAX_TOTAL_BYTES} B")
    if "modelDescription.xml" not in seen:
        problems.append("no modelDescription.xml at the archive root")
    if not problems:
        problems += _crc_problems(path)
    if problems:
        raise FmuFileError(f"{path}: unsafe or broken FMU archive: " + "; ".join(problems))
    return infos


def _crc_problems(path: Path) -> list[str]:
    """Read every entry once (zip CRC-32, deflate stream): a damaged FMU is refused, naming
    the entry, before fmpy or the loader meets it; one decompression, cached per file."""
    try:
        with zipfile.ZipFile(path) as zf:
            for info in zf.infolist():
                try:
                    with zf.open(info) as fh:
                        while fh.read(1 << 20):
                            pass
                except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
                    return [f"entry {info.filename!r} is damaged ({exc}): copy or download "
                            "the FMU again"]
    except (zipfile.BadZipFile, OSError) as exc:
        return [f"cannot read the archive ({exc})"]
    return []


def refuse_entities(path: Path, xml: bytes) -> None:
    upper = xml.upper()
    if b"<!DOCTYPE" in upper or b"<!ENTITY" in upper:
        raise FmuFileError(f"{path}: modelDescription.xml contains a DOCTYPE/ENTITY "
                           "declaration (refused: entity expansion)")


_UNZIPPED: dict = {}


def _remove_stale_extractions() -> None:
    """Remove extracted FMUs of processes that ended without cleaning up (killed)."""
    import os
    for folder in Path(tempfile.gettempdir()).glob("buscosim_fmu_*_*"):
        pid = folder.name.split("_")[2]
        if pid.isdigit() and int(pid) != os.getpid() and not running(int(pid)):
            remove_extractions(int(pid))


def remove_extractions(pid: int | None = None) -> None:
    """Remove the extracted FMUs of process ``pid`` (default: this one), e.g. of a worker
    that was killed and could not remove its own."""
    import os
    import shutil
    pid = os.getpid() if pid is None else pid
    for folder in Path(tempfile.gettempdir()).glob(f"buscosim_fmu_{pid}_*"):
        shutil.rmtree(folder, ignore_errors=True)


def adopt_inherited_extractions() -> None:
    """In a forked child: the FMUs its parent extracted are used as they are (no unzip per
    child), but they stay the parent's to remove — their finalizers (TemporaryDirectory's
    ``_finalizer``) and hard-exit cleanups are detached here; what the child extracts
    itself is named after it and removed by the parent when it ends."""
    for tmp in _UNZIPPED.values():
        tmp._finalizer.detach()
    pythonfmu.forget_hard_exit_cleanups()


def _remove_extractions() -> None:
    """At a normal exit: this process's extraction folders removed (quietly: left to their
    finalizers, each says ResourceWarning "Implicitly cleaning up" under ``-W always``)."""
    import os
    mine = f"buscosim_fmu_{os.getpid()}_"       # a forked child's inherited ones: the parent's
    for sha, tmp in list(_UNZIPPED.items()):
        if Path(tmp.name).name.startswith(mine):
            tmp.cleanup()
            del _UNZIPPED[sha]


def extracted(info) -> str:
    """Folder with the extracted FMU, one per FMU content for the whole process.

    Named after the process (``buscosim_fmu_<pid>_…``) so that a later process removes
    the folders of killed ones; normal exits remove their own.
    """
    import os
    if not _UNZIPPED:
        _remove_stale_extractions()
    if info.sha256 not in _UNZIPPED:
        tmp = tempfile.TemporaryDirectory(prefix=f"buscosim_fmu_{os.getpid()}_")
        try:
            with zipfile.ZipFile(info.path) as zf:
                zf.extractall(tmp.name)
        except (zipfile.BadZipFile, OSError, zlib.error) as exc:   # e.g. a bad CRC
            tmp.cleanup()
            raise FmuFileError(f"{info.path}: cannot extract the archive ({exc})") from None
        if not _UNZIPPED:              # after the first TemporaryDirectory: runs before
            atexit.register(_remove_extractions)        # the finalizers, which would warn
        _UNZIPPED[info.sha256] = tmp
        pythonfmu.on_hard_exit(tmp.cleanup)     # normal exits clean up by the finalizer
    return _UNZIPPED[info.sha256].name
