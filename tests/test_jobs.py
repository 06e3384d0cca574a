"""Independent jobs here or as Ray tasks (``--ray``, :mod:`lerobot_get.jobs`), on a local Ray cluster of this
machine with 2 workers: jobs run at once and come back in order, a failed one is named, and a real tiny
expert farm made on Ray equals the one made here and is resumed here with nothing redone."""

import json
import os
import sys
import time
from functools import partial
from pathlib import Path

import pytest

from lerobot_get.jobs import Job, JobError, run_jobs


class _Bar:
    def __init__(self):
        self.n = 0

    def update(self, n):
        self.n += n


def _meet(folder: Path, name: str, other: str, progress) -> dict:
    """Leave ``name`` in ``folder`` and wait for ``other``: only two jobs running at once both return."""
    (folder / name).touch()
    deadline = time.monotonic() + 60
    while not (folder / other).exists():
        if time.monotonic() > deadline:
            raise TimeoutError(f"{other} never came: the jobs did not run at once")
        time.sleep(0.05)
    return {"name": name, "pid": os.getpid(), "ran_here": progress is not None}


def _broken(message: str, progress) -> None:
    raise ValueError(f"{message}\nsecond line")


def test_jobs_run_here_one_after_another_in_order(tmp_path):
    bar, ended = _Bar(), []
    jobs = [Job(f"job {i}", partial(lambda i, progress: (i, progress is bar), i), units=1) for i in range(3)]
    assert run_jobs(jobs, progress=bar, done=lambda i, r: ended.append(i)) == [(0, True), (1, True), (2, True)]
    assert ended == [0, 1, 2] and bar.n == 0  # local jobs advance the bar themselves
    with pytest.raises(ValueError, match="broken"):  # here, an error stops at its job, as it was raised
        run_jobs([Job("bad", partial(_broken, "broken")), *jobs])


def test_jobs_on_ray_run_at_once_come_back_in_order_and_a_failure_is_named(ray_cluster, tmp_path):
    ray_cluster.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers cannot import tests/
    bar, ended = _Bar(), []
    jobs = [Job("first", partial(_meet, tmp_path, "a", "b"), cpus=1, units=2),
            Job("second", partial(_meet, tmp_path, "b", "a"), cpus=1, units=3)]
    results = run_jobs(jobs, ray="auto", progress=bar, done=lambda i, r: ended.append(i))
    assert [r["name"] for r in results] == ["a", "b"] and not any(r["ran_here"] for r in results)
    assert len({os.getpid(), *(r["pid"] for r in results)}) == 3  # two worker processes, neither this one
    assert sorted(ended) == [0, 1] and bar.n == 5
    ended.clear()
    with pytest.raises(JobError) as failure:
        run_jobs([Job("bad piece", partial(_broken, "no grasps")),
                  Job("good piece", partial(_meet, tmp_path, "c", "c"))], ray="auto", done=lambda i, r: ended.append(i))
    assert ended == [1]  # the other job ran to its end and was kept
    message = str(failure.value)
    assert message.startswith("1 of 2 jobs failed on Ray") and "bad piece: ValueError: no grasps" in message
    assert "\n" not in message


@pytest.mark.slow
def test_a_farm_made_on_ray_equals_the_one_made_here_and_resumes_here_with_nothing_redone(ray_cluster,
                                                                                          small_grasps, tmp_path):
    from lerobot_get.experts.farm import farm
    from lerobot_get.experts.train import ExpertConfig
    from lerobot_get.hands import get_hand
    from lerobot_get.sim.grasps import GraspSearch, cache_path, save_grasps

    # quick caches where the workers look: 001 for the reference load every manifest records, the strict
    # physics for the strict score
    for hand, physics in (("001", "fast"), ("139", "fast"), ("140", "fast"), ("139", "strict"), ("140", "strict")):
        save_grasps(small_grasps(hand, physics), cache_path(get_hand(hand), physics, GraspSearch()))
    config = ExpertConfig(num_envs=4, steps_per_env=2, actor_hidden=(32,), critic_hidden=(32,), eval_envs=2,
                          eval_steps=4, final_eval_envs=2, final_eval_steps=4, eval_minutes=0.0,
                          checkpoint_minutes=0.0, threads=1)
    settings = dict(seeds=1, iterations=1, config=config, progress=False)
    here = farm(["139", "140"], tmp_path / "here", **settings)
    on_ray = farm(["139", "140"], tmp_path / "ray", ray="auto", **settings)
    assert on_ray == here and all(s["errors"] == {} for s in on_ray)  # the same trainings, the same scores
    assert _layout(tmp_path / "ray") == _layout(tmp_path / "here")
    timing = ("curve", "machine", "wall_time_s")  # wall times, and the machine's reference rate measured again
    for hand in ("139", "140"):
        made_here, made_on_ray = ({k: v for k, v in json.loads(
            (tmp_path / where / hand / "seed0" / "manifest.json").read_text()).items() if k not in timing}
            for where in ("here", "ray"))
        assert made_here == made_on_ray and "score" in made_on_ray
    for hand in ("139", "140"):
        run = tmp_path / "ray" / hand / "seed0"
        best = json.loads((tmp_path / "ray" / hand / "best" / "manifest.json").read_text())
        assert best == json.loads((run / "manifest.json").read_text()) and best["iterations"] == 1
        assert (tmp_path / "ray" / hand / "best" / "policy.pt").read_bytes() == (run / "policy.pt").read_bytes()
    assert json.loads((tmp_path / "ray" / "farm-0-of-1.json").read_text()) == on_ray
    trained = {p: p.stat().st_mtime_ns for p in (tmp_path / "ray").glob("*/seed*/*") if p.is_file()}
    assert farm(["139", "140"], tmp_path / "ray", **settings) == on_ray  # resumed here: every hand finished
    assert {p: p.stat().st_mtime_ns for p in trained} == trained  # nothing trained again


def _layout(folder: Path) -> list[str]:
    """The files of a farm folder (tensorboard's event files are named by time and process)."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if "tfevents" not in p.name)
