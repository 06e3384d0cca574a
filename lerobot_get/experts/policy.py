"""A trained expert as a policy: TorchScript from rsl-rl's exporter (observation normaliser folded in)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import torch

from lerobot_get.errors import ExpertError
from lerobot_get.hands.spec import Hand
from lerobot_get.paths import SHIPPED_EXPERTS


class ExpertPolicy:
    """Deterministic actions (envs, dof) in [-1, 1] from expert observations (envs, obs_dim).

    ``obs_dim`` is the task's proprioception, 3 steps of history x (dof joint angles in rad, dof PD
    targets in rad, sin and cos of the gait clock): ``3 * (2 * dof + 2)``.

    Args:
        module: the actor (TorchScript or a module with the same call), normaliser included.
        num_envs: how many envs it acts for (kept for the callers that size buffers by it).
    """

    def __init__(self, module: torch.nn.Module, num_envs: int):
        self.module = module.eval()
        self.num_envs = num_envs

    @classmethod
    def from_module(cls, model, num_envs: int) -> ExpertPolicy:
        """The policy of an rsl-rl ``MLPModel`` being trained (its JIT-compatible twin, without scripting).

        Args:
            model: the runner's inference policy (``runner.get_inference_policy()``).
            num_envs: how many envs it acts for.

        Returns:
            An :class:`ExpertPolicy` on a copy of the actor (evaluating it cannot move its normaliser).
        """
        return cls(model.as_jit(), num_envs)

    @classmethod
    def load(cls, path: str | Path, num_envs: int, hand: Hand | None = None) -> ExpertPolicy:
        """An exported expert (``policy.pt``, TorchScript) read with TorchScript's own loader.

        Args:
            path: the ``policy.pt``.
            num_envs: how many envs it acts for.
            hand: the hand it will drive; with a ``manifest.json`` beside ``path``, its joints must be
                the ones the expert was trained on.

        Returns:
            The :class:`ExpertPolicy`.

        Raises:
            ExpertError: the expert was trained on other joints, or the file is not a TorchScript module.
        """
        path = Path(path)
        manifest = path.with_name("manifest.json")
        if hand is not None and manifest.exists():
            trained = json.loads(manifest.read_text())
            if trained.get("joint_names") != hand.joint_names:
                raise ExpertError(f"expert {path} was trained on hand {trained.get('hand')} "
                                  f"(joints {trained.get('joint_names')}); "
                                  f"hand {hand.id} has joints {hand.joint_names}")
        try:  # TorchScript's own loader: it builds tensors and TorchScript modules only, never unpickles a
            # Python object (a pickle named policy.pt is refused here); the run's pickled checkpoint.pt is
            # read by experts.runner.load_checkpoint with weights_only=True
            module = torch.jit.load(str(path), map_location="cpu")
        except (RuntimeError, ValueError, OSError) as e:
            raise ExpertError(f"expert checkpoint {path} cannot be loaded: {str(e).splitlines()[0]}") from None
        return cls(module, num_envs)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Act.

        Args:
            obs: (envs, obs_dim) expert observations (the task's ``observation()``).

        Returns:
            (envs, dof) float32 delta actions, clipped to [-1, 1] (1 = 1/24 rad of PD target).

        Raises:
            ExpertError: the observation does not fit the network (an expert of another hand).
        """
        with torch.inference_mode():
            try:
                action = self.module(torch.as_tensor(obs, dtype=torch.float32))
            except RuntimeError as e:  # e.g. an expert of another hand: wrong observation size
                raise ExpertError(f"expert cannot act on observations of shape {tuple(obs.shape)}: "
                                  f"{str(e).splitlines()[0]}") from None
        return np.clip(action.numpy(), -1.0, 1.0)


def export_policy(runner, path: Path) -> Path:
    """Write the runner's current actor as TorchScript (rsl-rl's exporter), atomically.

    Args:
        runner: the rsl-rl ``OnPolicyRunner``.
        path: the ``policy.pt`` to write; its folder must exist.

    Returns:
        ``path``.
    """
    tmp = path.with_name(f".{path.name}.tmp")
    runner.export_policy_to_jit(str(path.parent), tmp.name)
    os.replace(tmp, path)
    return path


def resolve_expert(spec: str) -> Path:
    """Where an expert named on the command line is.

    Args:
        spec: ``expert:ID`` (a shipped expert), a ``policy.pt`` path, or the folder holding one.

    Returns:
        The ``policy.pt`` path (it exists).

    Raises:
        ExpertError: no shipped expert of that hand (the shipped ones are named), or no such file.
    """
    if spec.startswith("expert:"):
        path = SHIPPED_EXPERTS / spec.removeprefix("expert:") / "policy.pt"
        if not path.exists():
            shipped = sorted(p.name for p in SHIPPED_EXPERTS.glob("*") if (p / "policy.pt").exists())
            raise ExpertError(f"no shipped expert for hand {spec.removeprefix('expert:')!r} "
                              f"(shipped: {', '.join(shipped) or 'none'})")
        return path
    path = Path(spec)
    if path.is_dir():
        path = path / "policy.pt"
    if not path.exists():
        raise ExpertError(f"expert checkpoint {path} does not exist")
    return path


def list_experts(root: Path = SHIPPED_EXPERTS) -> list[dict]:
    """The experts under ``root`` (``expert list``), each manifest checked.

    Args:
        root: a folder of ``<hand>/manifest.json`` + ``policy.pt`` (default: the shipped experts).

    Returns:
        One row per hand, sorted by hand: ``hand``, ``deg_per_s``, ``drops_per_min``, ``env_steps``,
        ``wall_time_s`` (s), ``passes``, ``strict_deg_per_s`` (None if not scored), ``warm_start``
        (source hand or None), ``time_to_bar_s`` and ``steps_to_bar`` (to 12 deg/s in the quick
        evaluations; None if never), ``checkpoint`` (the ``policy.pt`` path).

    Raises:
        ExpertError: a manifest unreadable or missing a field, in another hand's folder, or without its
            ``policy.pt``.
    """
    rows = []
    for path in sorted(Path(root).glob("*/manifest.json")):
        try:
            m = json.loads(path.read_text())
            row = {"hand": str(m["hand"]), "deg_per_s": float(m["score"]["deg_per_s"]),
                   "drops_per_min": float(m["score"]["drops_per_min"]), "env_steps": int(m["env_steps"]),
                   "wall_time_s": float(m["wall_time_s"]), "passes": bool(m["passes"]),
                   "strict_deg_per_s": float(m["strict_score"]["deg_per_s"]) if m.get("strict_score") else None,
                   "warm_start": (m.get("warm_start") or {}).get("hand"),
                   "time_to_bar_s": None if m["time_to_12_deg_s"] is None else float(m["time_to_12_deg_s"]),
                   "steps_to_bar": None if m["steps_to_12_deg_s"] is None else int(m["steps_to_12_deg_s"]),
                   "checkpoint": str(path.with_name("policy.pt"))}
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
            raise ExpertError(f"{path} is not a valid expert manifest: {type(e).__name__}: {e}") from None
        if row["hand"] != path.parent.name:
            raise ExpertError(f"{path} is the manifest of hand {row['hand']!r}, "
                              f"but sits in folder {path.parent.name!r}")
        if not Path(row["checkpoint"]).exists():
            raise ExpertError(f"{path}: its checkpoint {row['checkpoint']} is missing")
        rows.append(row)
    return rows
