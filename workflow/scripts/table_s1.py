"""Table S1 from the configuration actually used (simulator.tables.table_s1)."""
import sys

from simulator import io, provenance
from simulator.tables import table_s1, to_markdown

log = sys.stderr = open(snakemake.log[0], "w")   # kept open: a traceback lands in the log
seeds = [snakemake.params.seed + r for r in range(snakemake.params.replicates)]
provenance.set_output_context(snakemake.config, seeds=seeds)   # config hash and seeds in every output
t = table_s1(snakemake.params.base, snakemake.params.defaults, snakemake.params.grids,
             snakemake.params.seed, snakemake.params.replicates)
io.write_csv(snakemake.output.csv, t)
io.write_text(snakemake.output.md, to_markdown(t, "Table S1: simulation parameters used"))
