"""Quasi-static check of the reference run (simulator.verify.quasi_static)."""
import sys
from pathlib import Path

from simulator import io, verify

log = sys.stderr = open(snakemake.log[0], "w")   # kept open: a traceback lands in the log
d = verify.quasi_static(Path(snakemake.input.tissue).parent, snakemake.params.steps, snakemake.params.gtol)
io.write_csv(snakemake.output.csv, d)
