"""What every benchmark shares: its quick mode, and the FMUs it times.

``--quick`` (or ``BUSCOSIM_BENCH_QUICK=1``): tiny sizes and one round, so that
``tests/test_benchmarks.py`` can smoke-run every benchmark (it checks the exit status and
that each documented key is printed with a finite value). The numbers of a quick run mean
nothing; the README's figures come from full runs.
"""
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
QUICK = "--quick" in sys.argv[1:] or os.environ.get("BUSCOSIM_BENCH_QUICK") == "1"
if "--quick" in sys.argv:
    sys.argv.remove("--quick")
    os.environ["BUSCOSIM_BENCH_QUICK"] = "1"       # benchmarks run by benchmarks, too


def _cached_bytecode() -> None:
    """Our packages' bytecode written before anything is timed, as the first run writes it
    on any machine that caches bytecode. Where the environment says not to (this one sets
    PYTHONDONTWRITEBYTECODE=1), every process would compile our 179 modules again: 0.15 s of
    a 0.9 s ``buscosim run``, which no user's second run pays."""
    if sys.flags.dont_write_bytecode:
        import compileall
        for package in ("cosim", "joint_model", "vehicle_model"):
            compileall.compile_dir(ROOT / package, quiet=1)


_cached_bytecode()


def size(full, quick):
    """``full``, or ``quick`` in quick mode."""
    return quick if QUICK else full


def fmu_folder(tmp) -> Path:
    """The project's ``fmus/`` when ``buscosim build`` made it, else ours built into ``tmp``."""
    built = ROOT / "fmus"
    if (built / "joint_A.fmu").is_file() and (built / "vehicle.fmu").is_file():
        return built
    from cosim.bus.build import build_all
    build_all(Path(tmp) / "fmus")
    return Path(tmp) / "fmus"
