"""GETPolicy: bias tables and masks, order invariance, losses, ablation flags, LeRobot save/load and CLI."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import run_lerobot

from lerobot_get.cli import main
from lerobot_get.hands import get_hand, hand_code
from lerobot_get.hands.graph import embodiment_graph
from lerobot_get.hands.kinematics import joint_positions as numpy_joint_positions
from lerobot_get.machine import native_bf16
from lerobot_get.policies.get import (
    ABLATIONS,
    GETConfig,
    GETModel,
    GETPolicy,
    make_get_pre_post_processors,
)
from lerobot_get.policies.get.configuration_get import demo_schema_config
from lerobot_get.policies.get.modeling_get import tokens
from lerobot_get.policies.get.structure import HandBank, joint_positions

BIN = Path(sys.executable).parent


def _rows(*ids, bank=None):
    bank = bank or HandBank()
    return bank(torch.tensor([float(hand_code(i)) for i in ids]))


def _model(name="GET", **overrides):
    torch.manual_seed(0)
    config = demo_schema_config("small", **(ABLATIONS[name] | {"dropout": 0.0, "history": 2} | overrides))
    return GETModel(config).eval(), config


def _run(model, rows, x):
    with torch.no_grad():
        return model(x, rows["mask"], rows["spd"], rows["parent_distance"], rows["child_distance"],
                     rows["dfs_position"])


def _tokens(rows, seed=0):
    g = torch.Generator().manual_seed(seed)
    b = rows["mask"].shape[0]
    q = rows["lower"][:, None] + (rows["upper"] - rows["lower"])[:, None] * torch.rand(b, 2, 16, generator=g)
    return tokens(rows, q, q + 0.01, torch.rand(b, 2, 2, generator=g))


def test_torch_fk_matches_the_hand_family_for_mixed_batches():
    ids = ["001", "139", "204", "605", "236", "009"]
    rows = _rows(*ids)
    q = rows["lower"] + (rows["upper"] - rows["lower"]) * torch.rand(len(ids), 16, dtype=torch.float64)
    pos = joint_positions({k: v.double() if v.is_floating_point() else v for k, v in rows.items()}, q)
    for b, hand_id in enumerate(ids):
        hand = get_hand(hand_id)
        slots = [int(j) for j in hand.joint_names]
        np.testing.assert_allclose(pos[b, slots].numpy(), numpy_joint_positions(hand, q[b, slots].numpy()), atol=1e-6)
        assert torch.all(pos[b][~rows["mask"][b]] == 0)


def test_bias_tables_and_masks():
    model, config = _model()
    rows = _rows("139")
    bias = model.attention_bias
    masks = bias(rows["spd"], rows["parent_distance"], rows["child_distance"], rows["mask"])
    assert len(masks) == config.n_layers and masks[0].shape == (config.n_heads, 1, 16, 16)  # heads-major
    present = rows["mask"][0]
    assert torch.isinf(masks[0][:, 0, :, ~present]).all() and torch.isfinite(masks[0][:, 0][:, :, present]).all()
    hand = get_hand("139")
    graph = embodiment_graph(hand)
    slots = [int(j) for j in hand.joint_names]
    assert torch.equal(rows["spd"][0][slots][:, slots], torch.tensor(graph.spd))
    assert torch.equal(rows["parent_distance"][0][slots][:, slots], torch.tensor(graph.parent_distance))
    # motor 1 (index MCP side, on the palm) is an ancestor of motor 3 (index DIP): 1 -> 0 -> 2 -> 3
    i, j = 1, 3
    spd, parent = int(rows["spd"][0, i, j]), int(rows["parent_distance"][0, i, j])
    assert (spd, parent, int(rows["child_distance"][0, i, j])) == (3, 3, 0)
    assert int(rows["child_distance"][0, j, i]) == 3
    layer, head = 2, 1
    expected = (bias.spd.weight[spd + 1] + bias.parent.weight[parent] + bias.child.weight[0]).view(
        config.n_layers, config.n_heads)
    assert torch.allclose(masks[layer][head, 0, i, j], expected[layer, head])
    assert torch.all(bias.spd.weight[0] == 0) and torch.all(bias.parent.weight[0] == 0)
    assert 0.005 < bias.spd.weight[1:].std() < 0.05  # N(0, 0.02)


def test_padding_never_changes_real_tokens():
    model, _ = _model()
    rows = _rows("139")
    x = _tokens(rows)
    action, fk = _run(model, rows, x)
    absent = ~rows["mask"][0]
    noisy, rows2 = x.clone(), {k: v.clone() for k, v in rows.items()}
    noisy[0, absent] = torch.randn(int(absent.sum()), x.shape[-1]) * 10
    rows2["spd"][0][:, absent] = 3
    rows2["spd"][0][absent] = 5
    action2, fk2 = _run(model, rows2, noisy)
    assert torch.allclose(action, action2, atol=1e-6) and torch.allclose(fk, fk2, atol=1e-6)
    assert torch.all(action[0, absent] == 0)


def _permute(rows, x, perm):
    out = {k: v.clone() for k, v in rows.items()}
    for k in ("mask", "dfs_position"):
        out[k] = rows[k][:, perm]
    for k in ("spd", "parent_distance", "child_distance"):
        out[k] = rows[k][:, perm][:, :, perm]
    return out, x[:, perm]


def test_get_is_order_invariant_et_dfs_is_not():
    rows = _rows("001")
    x = _tokens(rows)
    perm = torch.randperm(16, generator=torch.Generator().manual_seed(1))
    for name in ("GET", "ET+DFS"):
        model, _ = _model(name)
        action, _ = _run(model, rows, x)
        permuted_rows, permuted_x = _permute(rows, x, perm)
        permuted_action, _ = _run(model, permuted_rows, permuted_x)
        assert torch.allclose(permuted_action, action[:, perm], atol=1e-5), name  # joints keep their identity
        # the same hand with its fingers listed in another order: another DFS numbering
        relisted = dict(rows, dfs_position=(rows["dfs_position"] + 4) % 16)
        relisted_action, _ = _run(model, relisted, x)
        changed = not torch.allclose(relisted_action, action, atol=1e-5)
        assert changed == (name == "ET+DFS"), name


def test_each_ablation_flag_changes_exactly_its_part():
    get_model, _ = _model("GET")
    names = {n for n, _ in get_model.named_parameters()}
    for name, flags in ABLATIONS.items():
        model, config = _model(name)
        assert config.variant() == name
        have = {n for n, _ in model.named_parameters()}
        expected = set(names)
        if not flags["spatial_bias"]:
            expected -= {"attention_bias.spd.weight"}
        if not flags["parent_child_bias"]:
            expected -= {"attention_bias.parent.weight", "attention_bias.child.weight"}
        if not flags["self_model"]:
            expected -= {"fk_head.weight", "fk_head.bias"}
        if flags["dfs_encoding"]:
            expected |= {"dfs_embedding.weight"}
        assert have == expected, name


def _policy(name="GET", **overrides):
    torch.manual_seed(0)
    return GETPolicy(demo_schema_config("small", **(ABLATIONS[name] | {"dropout": 0.0, "use_amp": False} | overrides)))


def _batch(ids, h=6, seed=0):
    g = torch.Generator().manual_seed(seed)
    rows = _rows(*ids)
    b = len(ids)
    q = rows["lower"][:, None] + (rows["upper"] - rows["lower"])[:, None] * torch.rand(b, h, 16, generator=g)
    q = q * rows["mask"][:, None]
    return {"observation.state": q, "observation.pd_target": q.clone(),
            "observation.phase": torch.rand(b, h, 2, generator=g),
            "observation.joint_mask": rows["mask"][:, None].float().expand(b, h, 16),
            "observation.hand_index": torch.tensor([float(hand_code(i)) for i in ids])[:, None].expand(b, h),
            "action": (torch.rand(b, 16, generator=g) * 2 - 1) * rows["mask"]}, rows


def test_losses_are_masked_to_present_joints():
    policy = _policy()
    batch, rows = _batch(["139", "001"])
    loss, logs = policy.forward(batch, reduction="none")
    junk = dict(batch, action=batch["action"] + 5 * (~rows["mask"]).float())  # targets at absent motors
    assert torch.allclose(policy.forward(junk, reduction="none")[0], loss)
    action, fk, _ = policy._predict(batch)
    mask = rows["mask"].float()
    true = joint_positions(rows, batch["observation.state"][:, -1])
    expected = ((action - batch["action"]) ** 2 * mask).sum(1) / mask.sum(1) \
        + 2.0 * (((fk - true) ** 2).sum(-1) * mask).sum(1) / (3 * mask.sum(1))
    assert torch.allclose(loss, expected, atol=1e-6)
    assert "fk_mm" in logs
    assert set(_policy("ET").forward(batch)[1]) == {"action_mse"}


def test_select_action_keeps_and_flushes_history():
    policy = _policy(history=3).eval()
    batch, rows = _batch(["139", "009"], h=1)
    frame = {k: v[:, 0] for k, v in batch.items() if k.startswith("observation.")}
    first = policy.select_action(frame)
    assert first.shape == (2, 16) and torch.all(first[~rows["mask"]] == 0)
    history = policy._history["observation.state"]
    assert history.shape == (2, 3, 16) and torch.equal(history[:, 0], history[:, 2])  # flushed with the first frame
    moved = dict(frame, **{"observation.state": frame["observation.state"] + 0.1 * rows["mask"]})
    policy.select_action(moved)
    assert torch.equal(policy._history["observation.state"][:, -1], moved["observation.state"])
    assert torch.equal(policy._history["observation.state"][:, 0], frame["observation.state"])
    policy.reset()
    assert torch.allclose(policy.select_action(frame), first)
    chunk = policy.predict_action_chunk(frame)
    assert chunk.shape == (2, 1, 16)
    with pytest.raises(ValueError,
                       match=r"missing \['observation.pd_target', 'observation.phase', 'observation.hand_index'\]"):
        policy.select_action({"observation.state": torch.zeros(1, 11)})  # a robot's angles, no processors


def test_zero_shot_hands_by_code_and_by_spec(user_home, tmp_path):
    from lerobot_get.hands.user import add_user_hand

    policy = _policy().eval()
    batch, _ = _batch(["204"], h=1)  # a new_graph hand, never trained on
    frame = {k: v[:, 0] for k, v in batch.items() if k.startswith("observation.")}
    assert policy.select_action(frame).shape == (1, 16)
    spec = tmp_path / "h.yaml"
    spec.write_text("name: two_fingers\nremoved_joints: [4, 5, 6, 7, 8, 9, 10, 11]\n")
    hand, _ = add_user_hand(spec)
    assert int(policy.bank(torch.tensor([float(hand_code("two_fingers"))]))["mask"].sum()) == 8
    stranger = GETPolicy(demo_schema_config("small", hands={"two_fingers": hand.to_dict()}))
    assert int(stranger.bank(torch.tensor([float(hand_code("two_fingers"))]))["mask"].sum()) == 8
    from lerobot_get.hands import HandError

    with pytest.raises(HandError, match="observation.hand_index 999999 names no known hand"):
        policy.bank(torch.tensor([999999.0]))


def test_save_load_round_trip_and_processors(tmp_path):
    from lerobot.policies.factory import get_policy_class, make_pre_post_processors

    policy = _policy().eval()
    policy.save_pretrained(tmp_path)
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["type"] == "get" and config["dim_model"] == 128 and config["spatial_bias"] is True
    loaded = get_policy_class("get").from_pretrained(tmp_path)
    batch, _ = _batch(["001", "139"])
    assert torch.allclose(loaded._predict(batch)[0], policy._predict(batch)[0])

    stats = {"observation.state": {"mean": torch.zeros(16), "std": torch.ones(16)}}
    pre, post = make_get_pre_post_processors(policy.config, dataset_stats=stats)
    pre.save_pretrained(tmp_path)
    post.save_pretrained(tmp_path)
    pre2, post2 = make_pre_post_processors(policy.config, pretrained_path=str(tmp_path))
    step_names = [type(s).__name__ for s in pre2.steps]
    assert "NormalizerProcessorStep" in step_names and "DeviceProcessorStep" in step_names
    frame = {k: v[:, -1] for k, v in batch.items() if k.startswith("observation.")}
    out, out2 = pre(frame), pre2(frame)
    for key in frame:
        assert torch.equal(out[key], out2[key]) and torch.equal(out[key], frame[key])  # IDENTITY: values untouched


def test_scheduler_warms_up_then_decays():
    from lerobot_get.policies.get.configuration_get import (
        InverseSqrtWithWarmupSchedulerConfig,
    )

    optimizer = torch.optim.Adam([torch.nn.Parameter(torch.zeros(1))], lr=1.0)
    scheduler = InverseSqrtWithWarmupSchedulerConfig(warmup_fraction=0.15).build(optimizer, 100)
    lrs = []
    for _ in range(100):
        lrs.append(optimizer.param_groups[0]["lr"])
        optimizer.step()
        scheduler.step()
    assert lrs[0] == pytest.approx(1 / 15) and max(lrs) == pytest.approx(1.0) and lrs.index(1.0) == 14
    assert lrs[59] == pytest.approx((15 / 60) ** 0.5)
    preset = GETConfig(preset="small")
    assert preset.get_optimizer_preset().betas == (0.9, 0.98) and preset.get_optimizer_preset().lr == 1.5e-4
    assert preset.get_optimizer_preset().grad_clip_norm == 1.0


@pytest.mark.slow
def test_lerobot_train_then_eval_through_the_real_cli(trained_get, tmp_path):
    checkpoint = trained_get
    saved = {p.name for p in checkpoint.iterdir()}
    assert {"config.json", "model.safetensors", "policy_preprocessor.json", "policy_postprocessor.json"} <= saved
    config = json.loads((checkpoint / "config.json").read_text())
    assert config["type"] == "get" and set(config["input_features"]) >= {"observation.state", "observation.hand_index"}
    eval_out = tmp_path / "eval"
    result = run_lerobot("lerobot-eval", f"--policy.path={checkpoint}", "--env.type=leap_cube", "--env.hand=139",
                         "--env.reward=deg_per_s", "--env.episode_length=20", "--eval.n_episodes=1",
                         "--eval.batch_size=1", "--policy.device=cpu", f"--output_dir={eval_out}", cwd=tmp_path)
    assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    info = json.loads((eval_out / "eval_info.json").read_text())
    assert info["overall"]["n_episodes"] == 1 and np.isfinite(info["overall"]["avg_sum_reward"])


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_attention_bias_gets_gradients_on_cuda():
    model, _ = _model()
    model = model.cuda().train()
    rows = {k: v.cuda() for k, v in _rows("001", "139").items()}
    x = _tokens({k: v.cpu() for k, v in rows.items()}).cuda()
    action, fk = model(x, rows["mask"], rows["spd"], rows["parent_distance"], rows["child_distance"],
                       rows["dfs_position"])
    (action.square().sum() + fk.square().sum()).backward()
    for table in (model.attention_bias.spd, model.attention_bias.parent, model.attention_bias.child):
        assert table.weight.grad is not None and table.weight.grad[1:].abs().sum() > 0


def test_model_card_comes_from_the_repository_template():
    policy = _policy()
    card = str(policy.generate_model_card("me/leap_demos", "get", None, ["x"]))
    assert "Graph Embodiment Transformer" in card and "Variant: **GET**" in card
    assert "| `observation.hand_index` | (1,) | which hand" in card and "datasets: me/leap_demos" in card


@pytest.mark.slow
def test_two_process_training_under_accelerate(demos, tmp_path):
    """LeRobot's multi-process path: accelerate launches 2 CPU processes (DDP over gloo)."""
    root, _ = demos
    out = tmp_path / "ddp"
    result = run_lerobot("accelerate", "launch", "--multi_gpu", "--num_processes", "2", "--num_machines", "1",
                         "--mixed_precision", "no", "--dynamo_backend", "no", str(BIN / "lerobot-train"),
                         "--policy.type=get", "--policy.preset=small", "--dataset.repo_id=local/two_hands",
                         f"--dataset.root={root}", "--policy.device=cpu", "--policy.push_to_hub=false",
                         "--wandb.enable=false", "--steps=2", "--batch_size=4", "--save_freq=2", "--num_workers=0",
                         f"--output_dir={out}", cwd=tmp_path)
    assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    assert "Effective batch size: 4 x 2 = 8" in result.stdout + result.stderr
    assert (out / "checkpoints" / "000002" / "pretrained_model" / "model.safetensors").exists()


@pytest.mark.slow
def test_fk_only_experiment_runs_resumes_and_plots(demos, tmp_path, capsys):
    from lerobot_get.eval.fk_only import fk_only

    root, _ = demos
    table = fk_only(seeds=1, minutes=0.02, out=tmp_path, dataset=root, models=("GET", "ET"), progress=False)
    assert set(table) == {"GET", "ET"} and table["GET"]["seeds"] == 1 and table["GET"]["mean_mm"] > 0
    runs = json.loads((tmp_path / "runs.json").read_text())
    assert [r["model"] for r in runs] == ["GET", "ET"] and len(runs[0]["new_graph_mm"]) == 10
    assert (tmp_path / "fk_only.png").stat().st_size > 1000
    again = fk_only(seeds=1, minutes=0.02, out=tmp_path, dataset=root, models=("GET", "ET"), progress=False)
    assert again == table  # finished runs are kept, not redone
    assert main(["experiment", "fk-only", "--seeds", "0"]) == 2
    assert "--seeds must be >= 1" in capsys.readouterr().err


def test_per_env_history_restarts_after_an_episode_ends():
    policy = _policy(history=3).eval()
    batch, rows = _batch(["139", "139"], h=1)
    frame = {k: v[:, 0] for k, v in batch.items() if k.startswith("observation.")}
    policy.select_action(frame)
    policy.select_action(dict(frame, **{"observation.state": frame["observation.state"] + 0.1}))
    policy.reset_envs([1])
    fresh = dict(frame, **{"observation.state": frame["observation.state"] + 0.2})
    policy.select_action(fresh)
    history = policy._history["observation.state"]
    assert torch.equal(history[1], fresh["observation.state"][1].expand(3, 16))  # env 1: flushed with its new frame
    assert torch.allclose(history[0, 0], frame["observation.state"][0])  # env 0: still its old frames
    assert torch.allclose(history[0, 2], fresh["observation.state"][0])


def test_our_eval_runs_a_get_checkpoint(tmp_path, capsys, cached_grasps):
    cached_grasps("139")
    _policy().save_pretrained(tmp_path / "ckpt")
    assert main(["eval", "--hand", "139", "--policy", f"get:{tmp_path / 'ckpt'}", "--envs", "2", "--steps", "12",
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["hand"] == "139" and np.isfinite(result["deg_per_s"]) and result["steps"] == 12
    assert main(["eval", "--hand", "139", "--policy", f"get:{tmp_path}", "--envs", "2", "--steps", "12"]) == 2
    assert "is not a LeRobot checkpoint folder" in capsys.readouterr().err


def _dense_forward(model, rows, x):
    """GETModel's math written out on all 16 slots (no packing): every layer sees every token."""
    b, n = rows["mask"].shape
    masks = model.attention_bias(rows["spd"], rows["parent_distance"], rows["child_distance"], rows["mask"])
    h = model.embed(model.token_norm(x))
    if model.dfs_embedding is not None:
        h = h + model.dfs_embedding(rows["dfs_position"])
    for layer, mask in zip(model.layers, masks, strict=True):
        mask = mask.transpose(0, 1)  # (B, heads|1, N|1, N)
        d = h.shape[-1]
        q, k, v = layer.qkv(layer.norm_attention(h)).view(b, n, 3, layer.heads, d // layer.heads).permute(2, 0, 3, 1, 4)
        attended = torch.softmax(q @ k.transpose(-1, -2) / (d // layer.heads) ** 0.5 + mask, -1) @ v
        h = h + layer.out(attended.transpose(1, 2).reshape(b, n, d))
        h = h + layer.feedforward(layer.norm_feedforward(h))
    h = model.final_norm(h)
    return model.action_head(h)[..., 0] * rows["mask"], model.fk_head(h) * rows["mask"][..., None]


def test_packed_tokens_equal_the_dense_computation():
    """The packed, heads-major path against the math written out on all 16 slots, fp32: outputs and
    every parameter's gradient within 1e-5. Only the order of fp32 sums differs (packed vs dense matmuls,
    the mask added inside ``baddbmm``): ~1e-7 relative per op, through 4 layers on values of order 1."""
    for name in ("GET", "ET+DFS"):
        model, _ = _model(name, self_model=True)
        rows = _rows("001", "139", "204", "585", "009", "139")  # 16, 11, 8, 10, 14 joints; a hand twice
        x = _tokens(rows)
        action, fk = _run(model, rows, x)
        with torch.no_grad():
            dense_action, dense_fk = _dense_forward(model, rows, x)
        assert torch.allclose(action, dense_action, atol=1e-5) and torch.allclose(fk, dense_fk, atol=1e-5), name
        alone, _ = _run(model, _rows("204"), x[2:3])  # a sample's output does not depend on its batch
        assert torch.allclose(alone, action[2:3], atol=1e-5), name
        model.train()  # dropout 0: training computes the same, and so do the gradients
        grads = []
        for forward in (model, lambda *a: _dense_forward(model, rows, x)):
            model.zero_grad()
            action, fk = forward(x, rows["mask"], rows["spd"], rows["parent_distance"], rows["child_distance"],
                                 rows["dfs_position"])
            ((action - 0.3) ** 2 + fk.square().sum(-1)).sum().backward()
            grads.append({k: p.grad.clone() for k, p in model.named_parameters() if p.grad is not None})
        assert grads[0].keys() == grads[1].keys(), name
        assert (name == "GET") == any("attention_bias" in k for k in grads[0]), name  # ET+DFS has no bias tables
        for key, grad in grads[0].items():
            assert torch.allclose(grad, grads[1][key], atol=1e-5), (name, key)


def test_cpu_dropout_drops_p_and_keeps_the_expectation():
    from lerobot_get.policies.get.modeling_get import Dropout

    torch.manual_seed(0)
    drop = Dropout(0.1).train()
    x = torch.ones(300_001)  # not a multiple of 4: the last draw is cut
    y = drop(x)
    kept = y != 0
    assert torch.all(y[kept] == torch.tensor(32768 / (32768 - 3277)))  # 1 / P(keep), P(drop) = 3277 / 2^15
    dropped = 1 - kept.double().mean().item()
    assert abs(dropped - 0.1) < 5 * (0.1 * 0.9 / len(x)) ** 0.5  # binomial, 5 sigma
    for lane in range(4):  # each of a draw's four 15-bit lanes drops at the same rate
        share = 1 - kept[lane::4].double().mean().item()
        assert abs(share - 0.1) < 5 * (0.1 * 0.9 * 4 / len(x)) ** 0.5, lane
    assert abs(y.double().mean().item() - 1) < 0.01
    assert not torch.equal(drop(x), y)  # a fresh mask every call
    g = torch.ones(10, 7, requires_grad=True)
    out = drop(g)
    out.sum().backward()
    assert torch.equal(g.grad, out.detach())  # the gradient is the same factor
    assert torch.equal(drop.eval()(x), x) and torch.equal(Dropout(0.0).train()(x), x)


def test_history_windows_equal_lerobots_delta_loader(demos):
    from lerobot.datasets import LeRobotDataset

    from lerobot_get.datasets.history import HISTORY_KEYS, HistoryWindows

    root, _ = demos
    h = 6
    lerobot = LeRobotDataset("local/two_hands", root=root, delta_timestamps={k: [d / 20 for d in range(1 - h, 1)]
                                                                           for k in HISTORY_KEYS})
    windows = HistoryWindows.from_root(root)
    assert len(windows) == len(lerobot) == lerobot.num_frames
    index = torch.arange(len(lerobot))
    ours = windows.batch(index, h)
    starts = 0
    for i in range(len(lerobot)):  # every frame: episode starts (first frame repeated) and the middles
        item = lerobot[i]
        for key in HISTORY_KEYS:
            assert torch.equal(ours[key][i], item[key]), (i, key)
        for key in ("observation.joint_mask", "action"):
            assert torch.equal(ours[key][i], item[key]), (i, key)
        starts += int(item["observation.state_is_pad"].any())
    assert starts > 0  # the check covered windows that reach before an episode's first frame


def test_lerobot_train_batches_get_their_history_in_memory(demos):
    from lerobot.datasets import LeRobotDataset
    from lerobot.datasets.factory import resolve_delta_timestamps

    from lerobot_get.datasets.history import HistoryWindows

    root, _ = demos
    policy = _policy()
    assert resolve_delta_timestamps(policy.config, LeRobotDataset("local/two_hands", root=root).meta) is None
    dataset = LeRobotDataset("local/two_hands", root=root)
    trained = GETPolicy(policy.config, dataset_meta=dataset.meta)
    trained.load_state_dict(policy.state_dict())
    # what lerobot-train's loader gives
    frames = torch.utils.data.default_collate([dataset[i] for i in (0, 3, 50, 101)])
    loss, _ = trained.forward(frames, reduction="none")
    with_history = HistoryWindows.from_dataset(dataset).batch(frames["index"], policy.config.history)
    assert torch.allclose(loss, policy.forward(with_history, reduction="none")[0])
    with pytest.raises(ValueError, match="GET trains on history windows"):
        policy.forward(frames)  # single frames, and no dataset to take their history from


@pytest.mark.skipif(not native_bf16(), reason="this CPU has no bf16 matmul, so GETPolicy keeps fp32 "
                    "(test_use_amp_stays_off_on_a_cpu_without_bf16)")
def test_bf16_is_close_to_fp32_and_its_checkpoint_loads(tmp_path):
    from lerobot.policies.factory import get_policy_class

    batch, _ = _batch(["001", "139", "204"])
    fp32 = _policy().eval()
    bf16 = _policy(use_amp=True).eval()
    bf16.load_state_dict(fp32.state_dict())
    action, fk, _ = fp32._predict(batch)
    action16, fk16, _ = bf16._predict(batch)
    assert action16.dtype == torch.float32 and not torch.equal(action16, action)  # bf16 really ran
    assert torch.allclose(action16, action, atol=0.03) and torch.allclose(fk16, fk, atol=0.03)  # bf16: 8-bit mantissa
    loss, loss16 = fp32.forward(batch)[0], bf16.forward(batch)[0]
    assert abs(float(loss16) - float(loss)) < 0.02 * float(loss)
    bf16.save_pretrained(tmp_path)
    assert json.loads((tmp_path / "config.json").read_text())["use_amp"] is True
    loaded = get_policy_class("get").from_pretrained(tmp_path).eval()
    frame = {k: v[:, -1] for k, v in batch.items() if k.startswith("observation.")}
    assert torch.allclose(loaded.select_action(frame), bf16.select_action(frame))


def test_use_amp_stays_off_on_a_cpu_without_bf16(monkeypatch):
    from lerobot_get.policies.get import configuration_get

    monkeypatch.setattr(configuration_get, "native_bf16", lambda: False)  # emulated bf16 is slower than fp32
    assert demo_schema_config("small", use_amp=True).use_amp is False
    assert demo_schema_config("paper").use_amp is False  # unset: the paper size would take bf16 where it is native
    monkeypatch.setattr(configuration_get, "native_bf16", lambda: True)
    assert demo_schema_config("small", use_amp=True).use_amp is True and demo_schema_config("paper").use_amp is True


def test_the_inference_cache_follows_hands_and_weights():
    policy = _policy().eval()
    for ids in (["001", "139"], ["204"], ["001", "139"], ["139", "001"]):  # another hand, then back, then reordered
        batch, _ = _batch(ids)
        with torch.no_grad():
            cached = policy._predict(batch)[0]
        policy.train()
        fresh = policy._predict(batch)[0].detach()  # training mode computes the hands' structure anew
        policy.eval()
        assert torch.allclose(cached, fresh, atol=1e-6), ids
    optimizer = torch.optim.SGD(policy.parameters(), lr=1.0)
    policy.train()
    policy.forward(batch)[0].backward()
    optimizer.step()  # new bias tables: the cached masks of these hands are stale
    policy.eval()
    with torch.no_grad():
        after = policy._predict(batch)[0]
    policy.train()
    assert torch.allclose(after, policy._predict(batch)[0].detach(), atol=1e-6)


@pytest.mark.parametrize("name, variant", [("get", "GET"), ("get_offline", "GET"), ("et", "ET")])
def test_the_shipped_policies_load_and_act_on_hands_they_never_saw(name, variant):
    from lerobot_get.paths import SHIPPED_EXPERTS

    path = SHIPPED_EXPERTS.parent / "policies" / name
    policy = GETPolicy.from_pretrained(str(path)).eval()
    assert policy.config.variant() == variant and policy.config.preset == "small"
    batch, rows = _batch(["139", "585"], h=1)  # new_graph, new_graph_geo
    frame = {k: v[:, 0] for k, v in batch.items() if k.startswith("observation.")}
    action = policy.select_action(frame)
    assert action.shape == (2, 16) and torch.isfinite(action).all() and torch.all(action[~rows["mask"]] == 0)
    assert action[rows["mask"]].abs().max() > 0.01  # a trained policy, not zeros
