"""A general FMI 2.0 co-simulation master (it knows no bus and imports nothing else of cosim).

Safe loading and model info (:mod:`.fmu`), the slave, system spec and validation
(:mod:`.system`), SSP (:mod:`.ssp`), algorithms, execution, observers, generic
manipulators, parameter assignments and units, process isolation, atomic
outputs, errors, and the PythonFMU specifics (:mod:`.pythonfmu`).
"""
