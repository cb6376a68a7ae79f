"""One FMU instance behind one contract (:mod:`.contract`): FMI 2.0 and 3.0 Co-Simulation,
Model Exchange integrated by CVODE, the isolated slave whose FMU runs in a worker process,
and the one factory that picks among them. Imports the model room and the base.
"""
