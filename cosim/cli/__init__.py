"""The ``buscosim`` command line (argument parsing and commands only)."""
from .app import build_parser, entry, main

__all__ = ["build_parser", "entry", "main"]
