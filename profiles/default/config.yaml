# Local runs on one machine. Snakemake applies this file by itself: with no --workflow-profile,
# it looks for profiles/default/ (profile.yaml, else config.yaml) next to the Snakefile and in
# the current directory, so `snakemake all` is `snakemake --cores 2 ... all`. It is applied on
# top of any --profile (such as profiles/slurm), key by key; command-line options beat both.
# Skip it with `--workflow-profile none`.
cores: 2
keep-going: false
printshellcmds: true
rerun-incomplete: true
latency-wait: 60         # waits only when a job's output is missing; matches profiles/slurm
# the ILP scheduler (PuLP + CBC, the default) re-solves its problem at every job's end: on the
# full pipeline (661 jobs) the snakemake process took 38 % of a core (5:01 of CPU in 13:10, CBC's
# own processes aside) on a 2-core machine. Greedy honours the rules' priorities the same way.
scheduler: greedy
