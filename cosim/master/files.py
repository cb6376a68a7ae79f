"""Files written whole or not at all: a temporary file beside the target, then a rename.

A failed or interrupted write leaves the previous file (or nothing) behind, never a
truncated one; folders are created with an :class:`~cosim.master.errors.OutputError`
that names them.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from .errors import OutputError


@contextlib.contextmanager
def atomic_path(path, suffix: str = "", defer: bool = False):
    """Yield a temporary path in the target's folder; rename it to ``path`` on success.

    With ``defer`` the caller renames it (e.g. as a pair); it is removed if still there.
    """
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"cannot write {target}: folder {folder} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix or target.suffix,
                                   dir=folder)
    except OSError as exc:
        raise OutputError(f"cannot write {target}: {exc.strerror or exc}") from None
    os.close(fd)
    try:
        yield tmp
        if not defer:
            os.chmod(tmp, 0o666 & ~umask())      # mkstemp makes 0600; outputs follow the umask
            os.replace(tmp, target)
    except OSError as exc:
        raise OutputError(f"cannot write {target}: {exc.strerror or exc}") from None
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def umask() -> int:
    """The process's umask (read without changing it for longer than two calls)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8, '\\n' newlines)."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)


def ensure_dir(path) -> Path:
    """Create folder ``path`` (and parents) or raise :class:`OutputError`."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create folder {p}: {exc.strerror or exc}") from None
    return p


def json_text(obj, indent: int | None = None) -> str:
    """``obj`` as JSON text (RFC 8259): NaN and ±inf, which JSON has no word for (browsers and
    most languages refuse Python's ``NaN``), are written as null; other objects as ``str``."""
    import json
    try:                 # most objects hold no NaN: one pass of the C encoder
        return json.dumps(obj, indent=indent, default=str, allow_nan=False)
    except ValueError:   # "Out of range float values are not JSON compliant": nulls
        return json.dumps(_finite(obj), indent=indent, default=str, allow_nan=False)


def _finite(x):
    if isinstance(x, float):
        return x if x == x and x not in (float("inf"), float("-inf")) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x
