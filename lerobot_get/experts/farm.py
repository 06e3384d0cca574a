"""Train experts for many hands and seeds; keep the best seed per hand; mark hands below GET-Zero's bar.

Layout under ``out``: ``<hand>/seed<k>/`` (one training each: checkpoint, tensorboard, manifest) and
``<hand>/best/`` (``policy.pt`` + ``manifest.json`` of the best finished seed, the shippable part).
A re-run skips finished seeds, resumes interrupted ones and extends finished ones given more
iterations; ``shard=(i, n)`` takes every n-th hand starting at i, so machines or job-array tasks
split a list without talking to each other.
"""

from __future__ import annotations

import json
import shutil
from functools import partial
from pathlib import Path

from lerobot_get.errors import ExpertError
from lerobot_get.experts.config import ExpertConfig
from lerobot_get.experts.train import meets_bar, train_expert
from lerobot_get.experts.warm_start import nearest_expert
from lerobot_get.files import write_atomic
from lerobot_get.hands import Hand, get_hand
from lerobot_get.jobs import Job, run_jobs
from lerobot_get.paths import SHIPPED_EXPERTS


def parse_shard(text: str) -> tuple[int, int]:
    try:
        i, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise ExpertError(f"--shard must look like i/n (e.g. 0/4), got {text!r}") from None
    if n < 1 or not 0 <= i < n:
        raise ExpertError(f"--shard {text!r}: need 0 <= i < n")
    return i, n


def farm(hand_ids: list[str], out: str | Path, seeds: int = 3, shard: tuple[int, int] = (0, 1),
         iterations: int = 700, minutes: float | None = None, config: ExpertConfig | None = None,
         progress: bool = True, ship: str | Path | None = None, screen: int | None = None,
         warm_start: bool = False, stop_at: float | None = None, ray: str | None = None) -> list[dict]:
    """Returns one summary per hand of this shard: best seed, its score, and whether it passes; the
    shard's ``farm-<i>-of-<n>.json`` holds them with the entries of hands farmed by earlier runs.
    With ``ship``, each hand's best ``policy.pt`` + ``manifest.json`` are also copied to ``ship/<hand>/``
    when it meets the bar (>= 12 deg/s, <= 2 drops/min): only passing experts are shipped. With ``screen``, every seed
    first trains ``screen`` iterations and only the best of them goes on to ``iterations``: the
    seeds' learning curves part late (docs/experts.md, "The farm"), and 3 seeds at full length cost 3x. With
    ``warm_start``, each hand begins from the nearest shipped expert by graph (read when the hand starts,
    so hands shipped earlier in the same farm count). ``stop_at``: see :func:`train_expert`. ``ray``: train
    the hands as Ray tasks, one per hand with ``config.threads`` CPUs (:func:`~lerobot_get.jobs.run_jobs`;
    ``out`` and ``ship`` on a filesystem every worker sees).
    """
    out, ship = Path(out), None if ship is None else Path(ship)
    if ray is not None:  # a worker's working directory is not this one
        out, ship = out.resolve(), ship and ship.resolve()
    out.mkdir(parents=True, exist_ok=True)
    i, n = shard
    summary_file = out / f"farm-{i}-of-{n}.json"
    _read_summaries(summary_file)  # a broken summary fails here, before any training
    summaries = []

    def write_summaries() -> None:
        # re-read: hands farmed by earlier (or concurrent) runs of this shard keep their entry
        merged = _read_summaries(summary_file) | {s["hand"]: s for s in summaries}
        write_atomic(summary_file, json.dumps(sorted(merged.values(), key=lambda s: s["hand"]), indent=1) + "\n")

    def keep(_: int, summary: dict) -> None:  # after every hand
        summaries.append(summary)
        write_summaries()

    settings = {"out": out, "seeds": seeds, "iterations": iterations, "screen": screen, "minutes": minutes,
                "config": config, "ship": ship, "warm_start": warm_start, "stop_at": stop_at}
    threads = (config or ExpertConfig()).threads
    jobs = [Job(f"expert {hand_id}", partial(_farm_hand, hand_id, **settings), threads) for hand_id in hand_ids[i::n]]
    results = run_jobs(jobs, ray, progress, keep)
    write_summaries()
    return results


def _farm_hand(hand_id: str, progress: bool | None, *, out: Path, seeds: int, iterations: int, screen: int | None,
               minutes: float | None, config: ExpertConfig | None, ship: Path | None, warm_start: bool,
               stop_at: float | None) -> dict:
    """One hand of the farm: train its seeds (the screen first), copy the best to ``best/`` (and ``ship``
    when it passes); returns its summary entry. ``progress``: show the trainings' bars (None on Ray)."""
    hand = get_hand(hand_id)
    runs, errors = {}, {}  # seed -> manifest, seed -> error text
    first = iterations if screen is None else min(screen, iterations)
    train = {"out": out / hand.id, "minutes": minutes, "config": config, "progress": bool(progress),
             "runs": runs, "errors": errors, "stop_at": stop_at,
             "warm_root": (ship or SHIPPED_EXPERTS) if warm_start else None}
    for seed in range(seeds):
        _train_seed(hand, seed, first, **train)
    if runs and first < iterations:  # only the screen's best seed gets the rest of the budget
        _train_seed(hand, _best(runs.values())["seed"], iterations, **train)
    manifests = list(runs.values())
    summary = {"hand": hand.id, "errors": errors}
    if not manifests:
        return summary | {"best_seed": None, "deg_per_s": None, "passes": False, "seeds": {}}
    best = _best(manifests)
    passes = meets_bar(best["score"])
    for target in [out / hand.id / "best"] + ([ship / hand.id] if ship and passes else []):
        replace_expert_folder(target, out / hand.id / f"seed{best['seed']}" / "policy.pt", best)
    return summary | {"best_seed": best["seed"], "deg_per_s": best["score"]["deg_per_s"],
                      "drops_per_min": best["score"]["drops_per_min"], "passes": passes,
                      "seeds": {str(m["seed"]): m["score"]["deg_per_s"] for m in manifests}}


def _best(manifests) -> dict:
    """The fastest seed that meets the bar; the fastest of all if none does."""
    return max(manifests, key=lambda m: (meets_bar(m["score"]), m["score"]["deg_per_s"]))


def _train_seed(hand: Hand, seed: int, iterations: int, out: Path, minutes: float | None, config: ExpertConfig | None,
                progress: bool, runs: dict[int, dict], errors: dict[str, str], warm_root: Path | None,
                stop_at: float | None) -> None:
    """Train (resume, extend) ``out/seed<seed>`` to ``iterations``, or take its finished manifest.

    A new run warm-starts from the nearest expert under ``warm_root`` (None: from scratch); a resumed or
    extended one from the expert its own run records.
    """
    run = out / f"seed{seed}"
    done = run / "manifest.json"
    if done.exists():
        manifest = json.loads(done.read_text())
        # a run stopped at the bar is finished if its final score kept it there; if not, it goes on
        if (minutes is not None or manifest["iterations"] >= iterations
                or (manifest.get("stopped_at_bar") and manifest["passes"])):
            runs[seed] = manifest
            return
    warm_start = None
    if (run / "progress.json").exists():
        source = json.loads((run / "progress.json").read_text())["identity"].get("warm_start")
        warm_start = None if source is None else (warm_root or SHIPPED_EXPERTS) / source / "policy.pt"
    elif warm_root is not None:
        warm_start = nearest_expert(hand, warm_root)[1]
    try:  # one failing seed must not stop the farm: record it and go on
        runs[seed] = train_expert(hand, run, seed=seed, iterations=iterations, minutes=minutes,
                                  resume=(run / "checkpoint.pt").exists(), config=config, progress=progress,
                                  warm_start=warm_start, stop_at=stop_at)
    except Exception as e:  # noqa: BLE001
        errors[str(seed)] = f"{type(e).__name__}: {e}"


def _read_summaries(path: Path) -> dict[str, dict]:
    if not path.exists():
        return {}
    try:
        return {s["hand"]: s for s in json.loads(path.read_text())}
    except (ValueError, TypeError, KeyError):
        raise ExpertError(f"{path} is not a farm summary (a JSON list of per-hand entries); "
                          "move it away to start a new one") from None


def replace_expert_folder(target: Path, policy: Path, manifest: dict) -> None:
    """``target`` becomes {policy.pt, manifest.json} of one seed, swapped in whole (never half of each)."""
    staging, old = target.with_name(f".{target.name}.new"), target.with_name(f".{target.name}.old")
    for leftover in (staging, old):
        shutil.rmtree(leftover, ignore_errors=True)
    staging.mkdir(parents=True)
    shutil.copyfile(policy, staging / "policy.pt")
    write_atomic(staging / "manifest.json", json.dumps(manifest, indent=1) + "\n")
    if target.exists():
        target.rename(old)
    staging.rename(target)
    shutil.rmtree(old, ignore_errors=True)
