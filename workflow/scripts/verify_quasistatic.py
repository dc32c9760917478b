"""Quasi-static check of the reference run (simulator.verify.quasi_static)."""
import sys
from pathlib import Path

from simulator import io, provenance, verify

log = sys.stderr = open(snakemake.log[0], "w")   # kept open: a traceback lands in the log
provenance.set_output_context(snakemake.config, inputs=snakemake.input)   # config hash and seeds in every output
d = verify.quasi_static(Path(snakemake.input.tissue).parent, snakemake.params.steps, snakemake.params.gtol)
io.write_csv(snakemake.output.csv, d)
