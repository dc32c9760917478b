"""Per-step summary of one run (simulator.analysis.run_summary)."""
import sys

import pandas as pd

from simulator import io
from simulator.analysis import run_summary

log = sys.stderr = open(snakemake.log[0], "w")   # kept open: a traceback lands in the log
summary = run_summary(pd.read_parquet(snakemake.input.tissue), pd.read_parquet(snakemake.input.cells))
io.write_frame(snakemake.output[0], summary)
