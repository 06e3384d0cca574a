"""``lerobot-get policy average``: the mean weights of several checkpoints of one run."""

import shutil
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file

from lerobot_get.cli import main

SHIPPED = Path(__file__).resolve().parents[2] / "checkpoints" / "policies"


def test_the_average_of_two_checkpoints_holds_their_mean_weights_and_loads(tmp_path, capsys):
    from lerobot_get.policies.hub import load_policy

    moved = tmp_path / "moved"
    shutil.copytree(SHIPPED / "get", moved)
    weights = load_file(moved / "model.safetensors")
    save_file({k: v + 2 if v.is_floating_point() else v for k, v in weights.items()}, moved / "model.safetensors")
    out = tmp_path / "averaged"
    assert main(["policy", "average", str(SHIPPED / "get"), str(moved), "--out", str(out)]) == 0
    assert f"score it with --policy get:{out}" in capsys.readouterr().out
    mean = load_file(out / "model.safetensors")
    assert mean.keys() == weights.keys()
    for name, value in weights.items():
        torch.testing.assert_close(mean[name], value + 1 if value.is_floating_point() else value, atol=1e-6, rtol=0)
    policy = load_policy(out)  # the processors and config came along: it loads and its weights are the mean
    torch.testing.assert_close(policy.state_dict()[next(iter(policy.state_dict()))].flatten()[:4],
                               mean[next(iter(policy.state_dict()))].flatten()[:4])


def test_averaging_refuses_one_checkpoint_and_checkpoints_of_other_models(tmp_path, capsys):
    assert main(["policy", "average", str(SHIPPED / "get"), "--out", str(tmp_path / "a")]) == 2
    assert "at least 2 checkpoints, got 1" in capsys.readouterr().err
    assert main(["policy", "average", str(SHIPPED / "get"), str(SHIPPED / "et"), "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "of another model" in err and err.count("\n") == 1
    assert not (tmp_path / "b").exists()
