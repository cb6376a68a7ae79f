"""Reaching a Dask scheduler that the user named (``--scheduler``): in a few seconds or a
configuration error that says what to do, never Dask's traceback after a 30 s wait."""
from __future__ import annotations

from ..master import ConfigError


def connect_scheduler(address: str, timeout_s: float = 10.0):
    """A Dask client of the scheduler at ``address``; ConfigError (the address and the fix,
    no traceback) when it cannot be reached within ``timeout_s`` seconds."""
    import logging

    from distributed import Client
    quiet = logging.getLogger("distributed")
    level = quiet.level
    quiet.setLevel(logging.CRITICAL)       # its retries' tracebacks say nothing more than ours
    try:
        return Client(address, timeout=timeout_s)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        why = str(exc).split("\n")[0] or type(exc).__name__
        raise ConfigError(f"--scheduler {address}: cannot reach the Dask scheduler within "
                          f"{timeout_s:g} s ({why}): start it with `dask scheduler` (and its "
                          "workers with `dask worker ADDRESS`) or check the address; "
                          "--scheduler-timeout waits longer") from None
    finally:
        quiet.setLevel(level)


def check_scheduler(address: str | None, timeout_s: float = 10.0) -> None:
    """Reach the scheduler at ``address`` once, before any case is planned (None: local)."""
    if address:
        connect_scheduler(address, timeout_s).close()
