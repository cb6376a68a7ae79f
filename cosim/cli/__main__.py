"""``python -m cosim.cli``: the same as the ``buscosim`` command."""
from . import entry

entry()
