"""Per-run time and relaxation statistics, and the slowest jobs (simulator.tables.run_statistics)."""
import sys
from pathlib import Path

from simulator import io, provenance
from simulator.tables import run_statistics, to_markdown

log = sys.stderr = open(snakemake.log[0], "w")   # kept open: a traceback lands in the log
provenance.set_output_context(snakemake.config, inputs=snakemake.input)   # config hash and seeds in every output
t = run_statistics([Path(f).parent for f in snakemake.input], Path(snakemake.params.benchmarks))
io.write_csv(snakemake.output.csv, t)
total = t["wall_seconds"].sum()
head = f"Total simulation wall time {total:.0f} s over {len(t)} runs; slowest first.\n\n"
io.write_text(snakemake.output.md, to_markdown(t, "Run statistics").replace("\n\n", "\n\n" + head, 1))
