"""What is connected: the system spec (TOML), its validated form, connection checks, parameter
assignments and SSP 1.0 import/export. Imports the model room and the base.
"""
