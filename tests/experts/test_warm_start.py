"""Warm starts: the nearest shipped expert by graph, weights moved by motor id, a warm-started training and farm."""

import json

import numpy as np
import pytest
import torch
from rsl_rl.modules import MLP, EmpiricalNormalization

from lerobot_get.errors import ExpertError
from lerobot_get.experts.farm import farm
from lerobot_get.experts.policy import ExpertPolicy
from lerobot_get.experts.train import ExpertConfig, train_expert
from lerobot_get.experts.warm_start import (
    graph_distance,
    lineage,
    mapped_actor_state,
    nearest_expert,
    observation_slots,
    stubs,
    training_hands,
)
from lerobot_get.hands import get_hand
from lerobot_get.hands.family import hand_split
from lerobot_get.paths import SHIPPED_EXPERTS

HISTORY = 3
TINY_WARM = dict(num_envs=16, steps_per_env=4, actor_hidden=(256, 128), critic_hidden=(32,), eval_envs=4,
                 eval_steps=10, final_eval_envs=4, final_eval_steps=10, eval_minutes=0.0, checkpoint_minutes=0.0)


class _Actor(torch.nn.Module):
    """The deterministic part of rsl-rl's MLPModel (normaliser, MLP), as the shipped policy.pt holds it."""

    def __init__(self, obs_dim: int, dof: int):
        super().__init__()
        self.obs_normalizer = EmpiricalNormalization(obs_dim)
        self.mlp = MLP(obs_dim, dof, [256, 128], "elu")

    def forward(self, x):
        return self.mlp(self.obs_normalizer(x))


def _shipped(hand_id: str):
    return torch.jit.load(str(SHIPPED_EXPERTS / hand_id / "policy.pt"))


def _experts(root, ids, warm_starts=None):
    """Shipped experts linked under ``root``; ``warm_starts`` (hand -> source) rewrites a manifest's source."""
    for hand_id in ids:
        (root / hand_id).mkdir(parents=True)
        (root / hand_id / "policy.pt").symlink_to(SHIPPED_EXPERTS / hand_id / "policy.pt")
        manifest = json.loads((SHIPPED_EXPERTS / hand_id / "manifest.json").read_text())
        if hand_id in (warm_starts or {}):
            manifest["warm_start"] = {"hand": warm_starts[hand_id]}
        (root / hand_id / "manifest.json").write_text(json.dumps(manifest))
    return root


def test_nearest_expert_keeps_the_thumb_covers_every_motor_and_prefers_the_closest_graph(tmp_path):
    root = _experts(tmp_path, ["001", "002", "006", "011", "103", "124", "129"])
    # a 3-joint thumb starts from a 3-joint thumb; a 4-joint thumb from a 4-joint one
    assert {h: nearest_expert(get_hand(h), root)[0].id for h in ("120", "221", "130", "003", "008")} == {
        "120": "124", "221": "124", "130": "129", "003": "001", "008": "006"}
    # with no 3-joint-thumb expert, the full-thumb twin (one motor more: 14) is next best
    full_only = _experts(tmp_path / "full", ["001", "002", "006", "011", "103"])
    assert {h: nearest_expert(get_hand(h), full_only)[0].id for h in ("120", "124", "129", "221")} == {
        "120": "002", "124": "006", "129": "011", "221": "103"}
    source, path = nearest_expert(get_hand("002"), root)  # never its own expert
    assert source.id == "001" and path == root / "001" / "policy.pt"
    assert graph_distance(get_hand("590"), get_hand("001")) == sum(link.extended for link in get_hand("590").links)
    with pytest.raises(ExpertError, match="no shipped expert under"):
        nearest_expert(get_hand("120"), SHIPPED_EXPERTS / "missing")


def test_a_source_that_drops_the_cube_comes_after_steadier_ones(tmp_path):
    """119 (4 3 4 4) has every motor of 120 (4 3 4 3), 124 (4 3 3 4) lacks one: 119 would be nearer, but its own
    score drops the cube 1.03 times a minute, so the steadier 124 goes first, and 119 only once it is steadier."""
    root = _experts(tmp_path, ["119", "124"])
    assert json.loads((root / "119" / "manifest.json").read_text())["score"]["drops_per_min"] > 1.0
    assert nearest_expert(get_hand("120"), root)[0].id == "124"
    manifest = json.loads((root / "119" / "manifest.json").read_text())
    manifest["score"]["drops_per_min"] = 0.5
    (root / "119" / "manifest.json").unlink()
    (root / "119" / "manifest.json").write_text(json.dumps(manifest))
    assert nearest_expert(get_hand("120"), root)[0].id == "119"
    # a flinging source still beats none of the same thumb
    assert nearest_expert(get_hand("120"), _experts(tmp_path / "only", ["119", "002"]))[0].id == "119"


def test_a_finger_cut_to_its_stub_starts_from_the_same_stub_before_a_steadier_whole_finger(tmp_path):
    """204 (1 3 2 4) has its index cut to a stub; 194 (1 3 4 4) too, 129 (4 3 2 4) has the whole index.
    129 is steadier (194's own score drops the cube 1.37 times a minute) and would go first without the
    stub rule; from 194, 204 turned the cube at 7.6 deg/s before any training, from 129 at 3.0."""
    root = _experts(tmp_path, ["129", "194"])
    assert stubs(get_hand("204")) == stubs(get_hand("194")) == {"index"} and not stubs(get_hand("129"))
    assert json.loads((root / "194" / "manifest.json").read_text())["score"]["drops_per_min"] > 1.0
    assert nearest_expert(get_hand("204"), root)[0].id == "194"
    assert nearest_expert(get_hand("130"), root)[0].id == "129"  # no stub: the whole fingers' source, as before
    assert nearest_expert(get_hand("204"), _experts(tmp_path / "whole", ["129"]))[0].id == "129"


def test_a_train_hand_never_starts_from_a_held_out_hands_expert(tmp_path):
    # 004 and 071 are new_graph hands: 014 (4 4 2 1) sits next to 004 (4 4 4 1), yet a train hand skips it
    root = _experts(tmp_path, ["004", "071", "011"])
    assert nearest_expert(get_hand("014"), root)[0].id == "011"
    assert nearest_expert(get_hand("024"), root)[0].id == "004"  # a new_graph hand may start from any expert
    with pytest.raises(ExpertError, match="lineage is training hands"):
        nearest_expert(get_hand("095"), _experts(tmp_path / "held_out", ["071"]))


def test_a_hand_that_may_teach_skips_experts_descended_from_held_out_hands(tmp_path):
    """An expert warm-started from 004's (a new_graph hand; 123's once was), 014's from 004's too and 014 is a
    validation hand: a train hand or one in no split starts from neither, even where the graph is nearer."""
    root = _experts(tmp_path, ["004", "014", "123", "120", "001"], warm_starts={"123": "004"})
    assert lineage("123", root) == ["123", "004"] and lineage("001", root) == ["001"]
    assert "014" not in training_hands() and "123" in training_hands() and "004" not in training_hands()
    assert nearest_expert(get_hand("121"), root)[0].id == "120"  # 123 (4 3 4 0) is no longer a source
    assert nearest_expert(get_hand("005"), root)[0].id == "001"  # 005 is in no split: it may teach too
    assert nearest_expert(get_hand("024"), root)[0].id in {"004", "014", "123"}  # a test hand may start anywhere


def test_no_shipped_teacher_descends_from_a_held_out_hand():
    """Every shipped expert that may teach the zero-shot student (a train hand that is not a validation hand, or
    a hand in no split) has a warm-start lineage of training hands only, so no test or validation hand's gait
    reaches a training set through a teacher."""
    shipped = sorted(m.parent.name for m in SHIPPED_EXPERTS.glob("*/manifest.json"))
    allowed = training_hands()
    teachers = [h for h in shipped if h in allowed or hand_split(h) is None]
    assert len(teachers) >= 36
    outside = {h: sources for h in teachers if not set(sources := lineage(h)[1:]) <= allowed}
    assert outside == {}


def test_mapping_onto_the_same_hand_is_the_source_policy():
    source = _shipped("002")
    hand = get_hand("002")
    actor = _Actor(HISTORY * (2 * hand.dof + 2), hand.dof)
    actor.load_state_dict(mapped_actor_state(source.state_dict(), actor.state_dict(), hand, hand, HISTORY))
    obs = torch.randn(64, HISTORY * (2 * hand.dof + 2))
    torch.testing.assert_close(actor(obs), source(obs))


def test_a_removed_motor_is_dropped_as_if_it_sat_at_its_mean():
    """002 -> 120 (motor 14 removed): on 002 observations whose motor-14 inputs equal the normaliser's mean,
    the mapped actor gives 002's actions for every other motor."""
    source, source_hand, target = _shipped("002"), get_hand("002"), get_hand("120")
    actor = _Actor(HISTORY * (2 * target.dof + 2), target.dof)
    actor.load_state_dict(mapped_actor_state(source.state_dict(), actor.state_dict(), source_hand, target, HISTORY))
    slots = observation_slots(source_hand, target, HISTORY)
    assert None not in slots and len(slots) == HISTORY * (2 * target.dof + 2)
    obs = torch.randn(32, HISTORY * (2 * source_hand.dof + 2))
    dropped = sorted(set(range(obs.shape[1])) - set(slots))
    assert len(dropped) == 2 * HISTORY  # q and target of motor 14, per frame
    obs[:, dropped] = source.state_dict()["obs_normalizer._mean"][0, dropped]
    kept = [source_hand.joint_names.index(name) for name in target.joint_names]
    torch.testing.assert_close(actor(obs[:, slots]), source(obs)[:, kept])


def test_a_motor_the_source_lacks_starts_blind():
    source, source_hand, target = _shipped("002"), get_hand("002"), get_hand("001")  # 001 has motor 11, 002 not
    actor = _Actor(HISTORY * (2 * target.dof + 2), target.dof)
    state = mapped_actor_state(source.state_dict(), actor.state_dict(), source_hand, target, HISTORY)
    new = target.joint_names.index("11")
    assert torch.all(state["mlp.4.weight"][new] == 0) and state["mlp.4.bias"][new] == 0
    blind = [k for k, src in enumerate(observation_slots(source_hand, target, HISTORY)) if src is None]
    assert len(blind) == 2 * HISTORY and torch.all(state["mlp.0.weight"][:, blind] == 0)
    other = _Actor(HISTORY * (2 * target.dof + 2), target.dof)  # a target actor with other hidden sizes
    other.mlp = MLP(HISTORY * (2 * target.dof + 2), target.dof, [64, 128], "elu")
    with pytest.raises(ExpertError, match="hidden sizes"):
        mapped_actor_state(source.state_dict(), other.state_dict(), source_hand, target, HISTORY)


@pytest.mark.slow
def test_a_warm_started_run_begins_as_its_source_and_records_it(tmp_path, monkeypatch):
    import lerobot_get.experts.train as train_module

    hand, source = get_hand("139"), SHIPPED_EXPERTS / "021" / "policy.pt"
    out = tmp_path / "run"
    manifest = train_expert(hand, out, iterations=0, config=ExpertConfig(**TINY_WARM), progress=False,
                            warm_start=source)
    assert manifest["warm_start"] == {"hand": "021", "policy": str(source)} and manifest["iterations"] == 0
    assert manifest["curve"][0]["env_steps"] == 0  # the source's gait scored unchanged
    # 0 iterations: the exported policy is the mapped source
    obs = np.random.default_rng(0).standard_normal((8, HISTORY * (2 * hand.dof + 2))).astype(np.float32)
    source_obs = np.zeros((8, HISTORY * (2 * get_hand("021").dof + 2)), dtype=np.float32)
    slots = observation_slots(get_hand("021"), hand, HISTORY)
    source_obs[:] = _shipped("021").state_dict()["obs_normalizer._mean"].numpy()
    source_obs[:, slots] = obs
    kept = [get_hand("021").joint_names.index(name) for name in hand.joint_names]
    np.testing.assert_allclose(ExpertPolicy.load(out / "policy.pt", 8, hand)(obs),
                               ExpertPolicy.load(source, 8)(source_obs)[:, kept], atol=1e-5)
    with pytest.raises(ExpertError, match="holds a run of"):  # resuming without the warm start mixes two runs
        train_expert(hand, out, iterations=1, resume=True, config=ExpertConfig(**TINY_WARM), progress=False)

    monkeypatch.setattr(train_module, "MAX_DROPS_PER_MIN", 1e9)
    monkeypatch.setattr(train_module, "PASS_DEG_PER_S", 1e9)  # no final score passes yet
    args = dict(seeds=1, iterations=5, config=ExpertConfig(**TINY_WARM), progress=False, warm_start=True,
                stop_at=-1e9)  # any evaluation meets this stop
    nearest = nearest_expert(hand)[0].id  # the farm's own pick: 129, a 3-joint thumb like 139's
    summary, = farm(["139"], tmp_path / "farm", **args)
    manifest = tmp_path / "farm" / "139" / "seed0" / "manifest.json"
    done = json.loads(manifest.read_text())
    assert done["warm_start"]["hand"] == nearest and done["stopped_at_bar"] and done["iterations"] == 0
    assert not done["passes"]  # stopped at the quick bar but below the final one: the next farm run goes on
    monkeypatch.setattr(train_module, "PASS_DEG_PER_S", -1e9)  # from now on every final score passes
    farm(["139"], tmp_path / "farm", **args)  # from the same warm start, until a new evaluation meets the stop
    extended = json.loads(manifest.read_text())
    assert extended["iterations"] == 1 and extended["stopped_at_bar"] and extended["warm_start"]["hand"] == nearest
    assert len(extended["curve"]) == 2 and extended["passes"]
    stamp = manifest.stat().st_mtime_ns
    farm(["139"], tmp_path / "farm", **args)  # stopped at the bar and kept it in its final score: finished
    assert manifest.stat().st_mtime_ns == stamp


@pytest.mark.slow
def test_a_warm_start_from_the_same_hands_run_continues_it_whole(tmp_path):
    import dataclasses

    hand = get_hand("139")
    first = tmp_path / "first"
    train_expert(hand, first, iterations=1, config=ExpertConfig(**TINY_WARM), progress=False)
    heavier = ExpertConfig(**TINY_WARM)
    heavier = dataclasses.replace(heavier, task=dataclasses.replace(
        heavier.task, reward=dataclasses.replace(heavier.task.reward, drop=3 * heavier.task.reward.drop)))
    manifest = train_expert(hand, tmp_path / "steady", iterations=0, config=heavier, progress=False,
                            warm_start=first / "policy.pt")
    assert manifest["warm_start"]["hand"] == "139"
    saved = [torch.load(run / "checkpoint.pt", weights_only=False) for run in (first, tmp_path / "steady")]
    for part in ("actor_state_dict", "critic_state_dict"):  # action std and critic included, not fresh
        for name, tensor in saved[0][part].items():
            torch.testing.assert_close(saved[1][part][name], tensor, msg=f"{part} {name}")
    assert saved[1]["infos"]["identity"]["reward"]["drop"] == 3 * saved[0]["infos"]["identity"]["reward"]["drop"]

    (first / "checkpoint.pt").unlink()  # a policy.pt alone: the motor-id warm start, with a fresh critic
    train_expert(hand, tmp_path / "mapped", iterations=0, config=heavier, progress=False,
                 warm_start=first / "policy.pt")
    mapped = torch.load(tmp_path / "mapped" / "checkpoint.pt", weights_only=False)
    assert not torch.equal(mapped["critic_state_dict"]["mlp.0.weight"], saved[0]["critic_state_dict"]["mlp.0.weight"])
