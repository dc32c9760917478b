"""Run one scene into its run folder (resuming an interrupted run of the same scene)."""
import json
import shutil
import sys
from pathlib import Path

from simulator.run import simulate
from simulator.scene import validate

out = Path(snakemake.output.tissue).parent
log = sys.stderr = open(snakemake.log[0], "w")   # kept open: a traceback lands in the log
scene = validate(snakemake.params.scene, f"run {out.name}")
status = out / "run.json"
if status.exists():
    st = json.loads(status.read_text())
    if st.get("status") in ("complete", "stopped") or json.loads(st["scene"]) != scene.data:
        shutil.rmtree(out)
simulate(scene, out, resume=True, progress=False, keep_partial=True)
print(json.loads(status.read_text())["status"], json.loads(status.read_text())["message"], file=log)
