"""The bus's default FMU paths and build backends: a module without imports, so that the
command line shows them in ``--help`` without loading numpy or fmpy."""

DEFAULT_JOINT_FMU = "fmus/joint_A.fmu"
DEFAULT_VEHICLE_FMU = "fmus/vehicle.fmu"
BACKENDS = ("native", "pythonfmu")
