"""One pending scheduler re-evaluation at a time: a workaround for a Snakemake 9 scheduler loop.

Snakemake's job scheduler ends every scheduling round by starting a ``threading.Timer`` that
wakes it again after ``--max-jobs-per-timespan``'s timespan (1 s by default), so that jobs held
back by the rate limit are submitted later. A round woken by anything else (a job's end, an
error) also starts one, so every finished job starts one more timer chain that never ends: after
k jobs the scheduler runs about k rounds a second, each of them stat-ing the inputs of every
ready job. On the 661-job paper pipeline that took a third of a core of a 2-core machine (14:45
CPU minutes in the first 45 minutes of the snakemake process alone), and on the 93-job CI
pipeline 8,054 rounds in 218 s. Upstream: snakemake/snakemake pull request 3744 (open).

:func:`coalesce_reevaluations` replaces the timer start with one that does nothing while a
re-evaluation at least as early is already pending, so the rate limit is still honoured (a blocked round is
retried within one timespan) but there is one chain, not one per job. The timer is a daemon
thread, so snakemake also no longer waits for it on exit. The Snakefile applies it to the
scheduler it runs under; other versions of the scheduler (no such method) are left alone.
"""
from __future__ import annotations

import threading
import time


def coalesce_reevaluations(scheduler_class) -> bool:
    """Patch ``scheduler_class._schedule_reevalutation`` (Snakemake's spelling) so that at most
    one re-evaluation timer is pending per scheduler.

    Parameters
    ----------
    scheduler_class : type
        ``snakemake.scheduling.job_scheduler.JobScheduler``.

    Returns
    -------
    bool
        True when the method was patched (now or before), False when the class has no such
        method (another Snakemake version: nothing done).
    """
    original = getattr(scheduler_class, "_schedule_reevalutation", None)
    if original is None:
        return False
    if getattr(original, "coalesced", False):
        return True
    guard = threading.Lock()

    def _schedule_reevalutation(self, delay) -> None:
        due = time.monotonic() + delay
        with guard:
            pending = getattr(self, "_reevaluation_due", None)
            if pending is not None and pending <= due:
                return   # a re-evaluation at least as early is already on its way
            self._reevaluation_due = due

        def fire():
            with guard:
                if getattr(self, "_reevaluation_due", None) == due:
                    self._reevaluation_due = None
            self._open_jobs.release()

        timer = threading.Timer(delay, fire)
        timer.daemon = True
        timer.start()

    _schedule_reevalutation.coalesced = True
    scheduler_class._schedule_reevalutation = _schedule_reevalutation
    return True
