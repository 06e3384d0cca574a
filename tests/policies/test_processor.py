"""GET's processors: the hand's code and joint mask are never normalised; an unbatched frame gets its batch
dimension on every schema key."""

import pytest
import torch
from lerobot.configs import FeatureType, NormalizationMode
from lerobot.policies.factory import make_policy_config, make_pre_post_processors
from lerobot.utils.feature_utils import dataset_to_policy_features

from lerobot_get.datasets.schema import FEATURES
from lerobot_get.hands import hand_code
from lerobot_get.policies.get import GETPolicy, make_get_pre_post_processors
from lerobot_get.policies.get.processor_get import NOT_NORMALISED

OBSERVATION_KEYS = [k for k in FEATURES if k != "action"]


def _config(mode: NormalizationMode):
    config = make_policy_config("get", device="cpu", preset="small",
                                normalization_mapping={"STATE": mode, "ACTION": mode})
    features = dataset_to_policy_features(FEATURES)
    config.output_features = {k: ft for k, ft in features.items() if ft.type is FeatureType.ACTION}
    config.input_features = {k: ft for k, ft in features.items() if k not in config.output_features}
    return config


def _frame(batch: tuple[int, ...] = (1,)) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    frame = {key: torch.rand(*batch, *FEATURES[key]["shape"], generator=g) for key in OBSERVATION_KEYS}
    frame["observation.joint_mask"] = torch.ones(*batch, 16)
    frame["observation.joint_mask"][..., 3] = 0.0
    frame["observation.hand_index"] = torch.full((*batch, 1), float(hand_code("139")))
    return frame


def test_a_mean_std_mapping_leaves_the_hand_code_and_the_joint_mask_untouched(tmp_path):
    # Statistics for every feature, as a dataset's meta/stats.json has them.
    stats = {key: {"mean": torch.full(f["shape"], 3.0), "std": torch.full(f["shape"], 2.0)}
             for key, f in FEATURES.items()}
    config = _config(NormalizationMode.MEAN_STD)
    pre, post = make_get_pre_post_processors(config, dataset_stats=stats)
    pre.save_pretrained(tmp_path)
    post.save_pretrained(tmp_path)
    loaded, _ = make_pre_post_processors(config, pretrained_path=str(tmp_path))
    for pipeline in (pre, loaded):
        frame = _frame()
        out = pipeline(dict(frame))
        for key in NOT_NORMALISED:
            assert torch.equal(out[key], frame[key]), f"{key} was normalised"
        torch.testing.assert_close(out["observation.state"], (frame["observation.state"] - 3.0) / 2.0)
        torch.testing.assert_close(out["observation.phase"], (frame["observation.phase"] - 3.0) / 2.0)


@pytest.mark.parametrize("key", OBSERVATION_KEYS)
def test_an_unbatched_frame_goes_through_select_action(key):
    config = _config(NormalizationMode.IDENTITY)
    torch.manual_seed(0)
    policy = GETPolicy(config).eval()
    pre, post = make_get_pre_post_processors(config)
    batched = _frame()
    with torch.no_grad():
        want = post(policy.select_action(pre(dict(batched))))
        policy.reset()
        unbatched = {k: v[0] for k, v in batched.items()}  # what a single env or a script hands over
        out = pre(unbatched)
        assert out[key].shape == batched[key].shape
        got = post(policy.select_action(out))
    assert got.shape == (1, 16)
    torch.testing.assert_close(got, want)
