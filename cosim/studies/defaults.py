"""Defaults of the studies that the command line shows in ``--help`` (no imports: the
parser stays light)."""

#: every N-th 1 ms step of a comparison's gust run is recorded, written and judged (and the
#: last): 100 Hz traces, 30 samples a period of the fastest mode (3 Hz), a tenth of the
#: bytes and of the run's cost of every step
TRACE_DECIMATION = 10
