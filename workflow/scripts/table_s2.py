"""Table S2: fitted growth rates of the kappa_f sweep (simulator.tables.table_s2)."""
import sys

from simulator import io, provenance
from simulator.plots import load_runs
from simulator.tables import render_table, table_s2, to_markdown

log = sys.stderr = open(snakemake.log[0], "w")   # kept open: a traceback lands in the log
provenance.set_output_context(snakemake.config, inputs=snakemake.input)   # config hash and seeds in every output
t = table_s2(load_runs(list(snakemake.input)))
io.write_csv(snakemake.output.csv, t)
io.write_text(snakemake.output.md, to_markdown(t, "Table S2: input and fitted growth rates"))
render_table(t, snakemake.output.png, "Table S2")
