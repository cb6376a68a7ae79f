"""The files a run writes: the CSV trace and its JSON sidecar as a pair, the crash-consistent
CSV stream, Parquet. Imports the execution, system and model rooms and the base.
"""
