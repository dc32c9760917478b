"""Per-run summaries: one row per step with the region and boundary means."""


rule summarise:
    input:
        tissue=f"{RUN_PATTERN}/tissue.parquet",
        cells=f"{RUN_PATTERN}/cells.parquet",
    output:
        f"{RUN_PATTERN}/summary.parquet",
    log:
        f"logs/summarise/{SCENE}/{RUNSPACE.wildcard_pattern}.log",
    resources:
        mem_mb=1000,
        runtime=5,
    priority: 1000000   # tiny: never queued behind a simulation
    localrule: True   # seconds per run: on SLURM it runs on the submit host, not as a job
    conda:
        "../envs/simulator.yaml"
    script:
        "../scripts/summarise.py"
