"""``python -m cosim.cli``: the same as the ``buscosim`` command."""
from .app import entry

entry()
