"""Draw one figure of the paper (simulator.plots.make_figure)."""
import sys

from simulator.plots import make_figure

log = sys.stderr = open(snakemake.log[0], "w")   # kept open: a traceback lands in the log
inputs = {k: list(v) for k, v in snakemake.input.items()}
make_figure(snakemake.params.label, inputs, snakemake.params.settings,
            snakemake.output.pdf, snakemake.output.png, snakemake.output.data)
