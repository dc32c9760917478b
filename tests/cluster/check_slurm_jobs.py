"""Did every job of a Snakemake run go through SLURM, with its rule's resources?

    squeue -h --states=all -o '%i|%T|%k|%m|%l|%C' | python tests/cluster/check_slurm_jobs.py SNAKEMAKE_LOG

SNAKEMAKE_LOG is the output of the `snakemake --profile profiles/slurm ...` run: its job
blocks ("rule NAME:" ... "resources: ..., mem_mb=M, ..., runtime=R") say what each rule asked
for. squeue (with MinJobAge long enough to still list finished jobs) says what SLURM was asked
for: the plugin's --comment "rule_NAME_wildcards_..." names the rule, %m is --mem, %l is -t.
Prints PASS/FAIL lines (run_slurm_test.sh counts them).
"""
from __future__ import annotations

import re
import sys
from collections import Counter


def line(ok: bool, name: str, detail: str = "") -> bool:
    print(f"{'PASS' if ok else 'FAIL'}  {name}" + (f"  ({detail})" if detail else ""), flush=True)
    return ok


def minutes(limit: str) -> int:
    """SLURM time limit [days-]hours:minutes:seconds (or minutes:seconds) -> minutes."""
    days, _, hms = limit.rpartition("-")
    parts = [int(p) for p in hms.split(":")]
    while len(parts) < 3:
        parts.insert(0, 0)
    h, m, s = parts
    return (int(days or 0) * 24 + h) * 60 + m + (s > 0)


def asked(log: str) -> tuple[dict[str, tuple[int, int]], Counter]:
    """Per rule (mem_mb, runtime) and the number of jobs, from Snakemake's job blocks."""
    res, count = {}, Counter()
    for block in re.split(r"\n(?=rule \S+:\n)", log):
        m = re.match(r"rule (\S+):\n", block)
        r = re.search(r"^\s*resources: (.*)$", block, re.M)
        if not (m and r):
            continue
        kv = dict(item.split("=", 1) for item in r.group(1).split(", ") if "=" in item)
        res[m.group(1)] = (int(kv["mem_mb"]), int(kv["runtime"]))
        count[m.group(1)] += 1
    return res, count


def main(log_path: str) -> int:
    log = open(log_path, encoding="utf-8").read()
    want, n_want = asked(log)
    rows = [r.split("|") for r in sys.stdin.read().splitlines() if r.strip()]
    done = [r for r in rows if r[1] == "COMPLETED"]
    failed = not line(bool(rows) and len(done) == len(rows) == sum(n_want.values()),
                      "every job of the run was a SLURM job and completed",
                      f"{sum(n_want.values())} jobs submitted by Snakemake, {len(done)} of {len(rows)} "
                      f"SLURM jobs COMPLETED")
    n_got = Counter()
    bad = []
    for jobid, _state, comment, mem, limit, cpus in rows:
        rule = re.match(r"rule_(.+?)(?:_wildcards_.*)?$", comment)
        rule = rule.group(1) if rule else "?"
        n_got[rule] += 1
        got = (int(mem.rstrip("M")) if mem.endswith("M") else -1, minutes(limit))
        if want.get(rule) != got or cpus != "1":
            bad.append(f"job {jobid} {rule}: --mem {mem} -t {limit} cpus {cpus}, rule asks {want.get(rule)}")
    failed += not line(n_got == n_want, "SLURM jobs per rule match Snakemake's jobs",
                       ", ".join(f"{k} {v}" for k, v in sorted(n_got.items())))
    failed += not line(not bad and bool(rows), "each SLURM job asked for its rule's mem_mb, runtime and threads",
                       "; ".join(bad) or ", ".join(f"{k}: {m} MB, {t} min" for k, (m, t) in sorted(want.items())))
    return 1 if failed else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1]))
