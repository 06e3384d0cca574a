"""Independent jobs (an expert farm's hands, Table 1's rows x seeds, a scoring's batches of hands) run
here one after another, or as Ray tasks on a cluster (``--ray auto`` / ``--ray ADDRESS``).

Each job writes its piece of a resumable run folder itself, so a cluster needs a filesystem every worker
sees at the same path; a lost worker costs only its piece, which the next run redoes. Results come back
to the caller in the jobs' order either way (docs/results.md, "On a cluster").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from lerobot_get.errors import LerobotGetError


class JobError(LerobotGetError):
    """Ray is missing or unreachable, or jobs failed on it (each named, with its error)."""


@dataclass(frozen=True)
class Job:
    """One independent piece of work.

    Args:
        name: what an error names, e.g. ``GET seed 1`` or ``expert 139``.
        run: ``run(progress)`` -> the job's result; ``progress`` is the caller's (see :func:`run_jobs`)
            when the job runs here, None on a Ray worker. Sent to Ray by pickling: a
            module-level function, or a ``functools.partial`` of one, with picklable arguments.
        cpus: the threads it uses (Ray's ``num_cpus`` for its task).
        units: progress units the job reports (e.g. hands scored); a Ray job's count when it ends.
    """

    name: str
    run: Callable[[Any], Any]
    cpus: int = 1
    units: int = 0


def run_jobs(jobs: list[Job], ray: str | None = None, progress=None,
             done: Callable[[int, Any], None] | None = None) -> list:
    """Run ``jobs``; returns their results in the jobs' order.

    Args:
        ray: None to run them here one after another (an error stops at its job, raised as is); ``auto``
            (the cluster ``ray start`` runs on this machine) or a Ray address (``HOST:PORT``,
            ``ray://HOST:PORT``) to run each as a Ray task with ``num_cpus=job.cpus``. A process already
            connected (``ray.init`` called) uses its connection. On Ray every job runs to its end: the
            failed ones are then named in one :class:`JobError`, and the finished ones' pieces are kept.
        progress: handed to local jobs (a bar, or a flag); a bar (``update(n)``) when a job has ``units``,
            advanced by them as a Ray job ends.
        done: ``done(index, result)`` as each job ends (in completion order on Ray): e.g. to keep its
            result on disk before the others finish.
    """
    if ray is None:
        results = []
        for i, job in enumerate(jobs):
            results.append(job.run(progress))
            if done is not None:
                done(i, results[-1])
        return results
    return _run_on_ray(jobs, _connect(ray), progress, done)


def _connect(address: str):
    try:
        import ray
    except ImportError:
        raise JobError("--ray needs Ray: pip install 'lerobot_policy_get[ray]' (ray>=2.40)") from None
    if not ray.is_initialized():
        try:
            ray.init(address=address, log_to_driver=False)
        except (ConnectionError, RuntimeError, ValueError) as e:
            raise JobError(f"--ray {address}: no Ray cluster to join ({_first_line(e)}); start one with "
                           "`ray start --head` or give its address") from None
    return ray


def _run_on_ray(jobs: list[Job], ray, progress, done) -> list:
    task = ray.remote(_call)
    pending = {task.options(num_cpus=job.cpus, name=job.name).remote(job.run): i for i, job in enumerate(jobs)}
    results, failed = [None] * len(jobs), []
    while pending:
        [ready], _ = ray.wait(list(pending), num_returns=1)
        i = pending.pop(ready)
        try:
            results[i] = ray.get(ready)
        except Exception as e:  # noqa: BLE001 - a failed job is reported with the others, after all have run
            failed.append(f"{jobs[i].name}: {_first_line(getattr(e, 'cause', None) or e)}")
            continue
        if jobs[i].units:
            progress.update(jobs[i].units)
        if done is not None:
            done(i, results[i])
    if failed:
        raise JobError(f"{len(failed)} of {len(jobs)} jobs failed on Ray (the others' results are kept; run "
                       f"again to redo these): " + "; ".join(failed))
    return results


def _call(run: Callable[[Any], Any]):
    return run(None)


def _first_line(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0] if text else ''}".rstrip(": ")
