"""Per-step summary of one run (simulator.analysis.run_summary)."""
import sys

import pandas as pd
import pyarrow.parquet as pq

from simulator import io, provenance
from simulator.analysis import run_summary

log = sys.stderr = open(snakemake.log[0], "w")   # kept open: a traceback lands in the log
provenance.set_output_context(snakemake.config, inputs=snakemake.input)   # config hash and seeds in every output
summary = run_summary(pd.read_parquet(snakemake.input.tissue), pd.read_parquet(snakemake.input.cells))
# the run's scene, its hash and seed travel with its summary
scene = {k: v for k, v in (pq.read_schema(snakemake.input.tissue).metadata or {}).items()
         if k in (b"scene", b"scene_hash", b"seed")}
io.write_frame(snakemake.output[0], summary, scene)
