"""rsl-rl's ``OnPolicyRunner`` as an expert training drives it: the per-iteration hook, a checkpoint reader
that unpickles nothing but data, and the pause on SIGINT/SIGTERM at the end of an iteration."""

from __future__ import annotations

import contextlib
import pickle
import re
import signal
import threading
from pathlib import Path

import torch
from rsl_rl.runners import OnPolicyRunner

from lerobot_get.errors import ExpertError


class Deadline(Exception):
    """Raised from the iteration hook to end ``learn()`` when the wall-time budget is spent."""


class TrainingPaused(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped a training at the end of an iteration, after checkpointing it.

    A ``KeyboardInterrupt``, so it passes the farm's per-seed ``except Exception`` and stops the farm.
    """


@contextlib.contextmanager
def pause_on_signals():
    """Within: SIGINT/SIGTERM only append to the yielded list (the hook checkpoints and stops at the end
    of the iteration, so a pause loses one iteration, not a checkpoint interval); a second signal
    acts as usual at once. Signals the process ignores (SIGINT in a background job) stay ignored."""
    requested: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield requested
        return
    previous = {}

    def request(signum, frame):
        requested.append(signum)
        signal.signal(signum, previous[signum])

    for signum in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(signum) is not signal.SIG_IGN:
            previous[signum] = signal.signal(signum, request)
    try:
        yield requested
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def load_checkpoint(path: Path) -> dict:
    """A ``checkpoint.pt`` read with ``torch.load(weights_only=True)``: tensors, numbers, strings and plain
    containers only. rsl-rl's own ``runner.load`` unpickles with ``weights_only=False``, where a crafted
    file runs code; this reader refuses anything but data, in one line, before any of it is used.

    Args:
        path: the run's ``checkpoint.pt`` (rsl-rl's save: state dicts, ``iter``, ``infos``).

    Returns:
        The checkpoint's dict: ``actor_state_dict``, ``critic_state_dict``, ``optimizer_state_dict``,
        ``iter``, ``infos`` (our run state: identity, counters, curve, random states).

    Raises:
        ExpertError: the file asks to build a Python object, cannot be read, or holds no rsl-rl state dicts.
    """
    try:
        loaded = torch.load(path, weights_only=True, map_location="cpu")
    except pickle.UnpicklingError as e:  # weights_only's refusal: the file names a Python object to build
        named = re.search(r"GLOBAL (\S+)", str(e))
        what = f"the Python object {named.group(1)}" if named else "a Python object"
        raise ExpertError(f"{path} is not a plain checkpoint: it asks to build {what} (only tensors, numbers and "
                          "plain containers are read); refused, nothing was loaded") from None
    except (RuntimeError, OSError, EOFError, ValueError) as e:
        raise ExpertError(f"{path} cannot be read (truncated, or not an expert checkpoint): "
                          f"{(str(e).splitlines() or [type(e).__name__])[0] or type(e).__name__}") from None
    if not isinstance(loaded, dict) or not {"actor_state_dict", "critic_state_dict", "optimizer_state_dict",
                                            "iter", "infos"} <= set(loaded):
        raise ExpertError(f"{path} is not an expert checkpoint (no rsl-rl state dicts in it)")
    return loaded


class HookedRunner(OnPolicyRunner):
    """rsl-rl's runner, its periodic ``save()`` (every iteration here) calling our between-iteration work
    (``ExpertTraining.on_iteration``); ``write_checkpoint`` is rsl-rl's own save."""

    hook = None

    def save(self, path: str, infos: dict | None = None) -> None:  # learn()'s periodic and final save
        self.hook()

    def write_checkpoint(self, path: str, infos: dict) -> None:
        super().save(path, infos)

    def load_safely(self, path: Path, load_cfg: dict | None = None) -> dict:
        """rsl-rl's ``load`` fed a checkpoint read by :func:`load_checkpoint` (never unpickled by rsl-rl)."""
        loaded = load_checkpoint(path)
        try:
            if self.alg.load(loaded, load_cfg, strict=True):
                self.current_learning_iteration = loaded["iter"]
        except (RuntimeError, ValueError, KeyError) as e:  # another network's shapes, a partial state dict
            raise ExpertError(f"{path} does not fit this run's networks: {str(e).splitlines()[0]}") from None
        return loaded["infos"]
