"""buscosim: co-simulation master, linearization and stability analysis."""
__version__ = "0.1.0"
