"""An FMU that carries its C sources and no binary for this platform, compiled here.

Source FMUs (FMI 2.0 ``<SourceFiles>``, FMI 3.0 ``sources/buildDescription.xml``) name their
files and preprocessor definitions; fmpy's ``build_platform_binary`` compiles them with CMake,
which a machine may not have (and, off Windows, leaves the model identifier's prefix on
every function, which a shared library must not have). The system C compiler does it in one
command, with an empty function prefix: every
source of the first build configuration, the FMU's ``sources/`` and the standard's headers
(fmpy ships them) on the include path, into ``binaries/<platform>/<model identifier>.so``
of a copy of the FMU; the original is not changed.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

from cosim.master.errors import ConfigError, FmuFileError
from cosim.master.files import atomic_path

_CFLAGS = ("-shared", "-fPIC", "-O2")


@dataclass(frozen=True)
class Compiled:
    """What was compiled: the new FMU, its library's member name, the sources, the command."""

    fmu: Path
    library: str
    sources: tuple
    command: str


def compile_sources(path, out) -> Compiled:
    """Compile the C sources of the FMU ``path`` into a copy ``out`` with a binary for this
    platform; FmuFileError names what is missing, ConfigError the compiler's complaint."""
    import fmpy

    from .info import PLATFORM_DIRS
    from .archive import check_archive
    path, out = Path(path), Path(out)
    check_archive(path)                      # a missing or unsafe archive, named as elsewhere
    try:
        md = fmpy.read_model_description(str(path), validate=False)
    except Exception as exc:
        raise FmuFileError(f"{path}: cannot read modelDescription.xml ({exc})") from None
    if not md.buildConfigurations or not md.buildConfigurations[0].sourceFileSets:
        raise FmuFileError(f"{path}: no source files listed (FMI 2.0 <SourceFiles>, FMI 3.0 "
                           "sources/buildDescription.xml): nothing to compile")
    config = md.buildConfigurations[0]
    lib = f"binaries/{PLATFORM_DIRS.get(md.fmiVersion, 'linux64')}/{config.modelIdentifier}.so"
    cc = shutil.which(os.environ.get("CC") or "cc")
    if cc is None:
        raise ConfigError("no C compiler found (set CC or install one, e.g. gcc)")
    with tempfile.TemporaryDirectory(prefix="buscosim_compile_") as tmp:
        with zipfile.ZipFile(path) as zf:
            zf.extractall(tmp)
        sources = [f for s in config.sourceFileSets for f in s.sourceFiles]
        missing = [f for f in sources if not (Path(tmp) / "sources" / f).is_file()]
        if missing:
            raise FmuFileError(f"{path}: sources/{', sources/'.join(missing)} listed but not "
                               "in the archive")
        defines = [f"-D{d.name}={d.value}" if d.value is not None else f"-D{d.name}"
                   for s in config.sourceFileSets for d in s.preprocessorDefinitions]
        # a shared library exports the standard's names: an empty function prefix (sources
        # written for static linking prefix them with the model identifier otherwise)
        defines.append(f"-DFMI{md.fmiVersion[0]}_FUNCTION_PREFIX=")
        includes = ["-I.", f"-I{Path(fmpy.__file__).parent / 'c-code'}"] + [
            f"-I{d}" for s in config.sourceFileSets for d in s.includeDirectories]
        target = Path(tmp) / lib
        target.parent.mkdir(parents=True, exist_ok=True)
        cmd = [cc, *_CFLAGS, *includes, *defines, "-o", str(target), *sources, "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True, cwd=Path(tmp) / "sources")
        if res.returncode != 0:
            raise ConfigError(f"{path}: compiling its sources failed:\n"
                              f"{res.stderr.strip()[:2000]}")
        _write_copy(path, out, lib, target)
    shown = " ".join([Path(cc).name, *_CFLAGS, *defines, *sources, "-lm"])
    return Compiled(out, lib, tuple(sources), shown)


def _write_copy(path: Path, out: Path, lib: str, target: Path) -> None:
    """The FMU's members and the new library, written atomically (OutputError names it)."""
    with atomic_path(out) as tmp_out:
        with zipfile.ZipFile(path) as zin, zipfile.ZipFile(tmp_out, "w",
                                                           zipfile.ZIP_DEFLATED) as zo:
            for info in zin.infolist():
                if info.filename != lib:
                    zo.writestr(info, zin.read(info.filename))
            zo.write(target, lib)
