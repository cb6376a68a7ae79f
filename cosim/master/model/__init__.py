"""One FMU file before any instance: the archive's safety checks and extraction, the model
description read into :class:`~cosim.master.model.info.ModelInfo`, units, FMI type families
and the rules PythonFMU's FMUs need. Imports only the master's base.
"""
