"""Names a package gives that are loaded on first use (``cosim.master``'s public API and
:mod:`cosim.master.process`): ``import cosim.master`` stays light."""
from __future__ import annotations

import importlib


def lazy_getattr(owner: str, namespace: dict, exports: dict):
    """A module ``__getattr__`` for ``owner`` (its name; ``namespace``: its globals) that
    loads each of ``exports`` (name -> (module below cosim.master, attribute there)) once."""
    def __getattr__(name: str):
        try:
            module, attr = exports[name]
        except KeyError:
            raise AttributeError(f"module {owner!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(f"cosim.master.{module}"), attr)
        namespace[name] = value          # loaded once
        return value
    return __getattr__
