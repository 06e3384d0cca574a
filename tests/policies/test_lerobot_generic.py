"""LeRobot v0.6.1's generic policy checks (its tests/policies/test_policies.py) with ``get`` among the policies:
config / class lookup and the ``config`` annotation, make_policy from an env config, and the save/load round trip
with the demo schema's features."""

import inspect

import torch
from lerobot.configs import FeatureType
from lerobot.policies.factory import get_policy_class, make_policy, make_policy_config, make_pre_post_processors
from lerobot.utils.feature_utils import dataset_to_policy_features

from lerobot_get.datasets.schema import FEATURES
from lerobot_get.policies.get import GETConfig, GETPolicy
from lerobot_get.sim.lerobot_env import LeapCubeEnv


def _config(**kwargs) -> GETConfig:
    """``get``'s config with the demo schema's features, as LeRobot's tests set them from a dataset's metadata."""
    config = make_policy_config("get", device="cpu", preset="small", **kwargs)
    features = dataset_to_policy_features(FEATURES)
    config.output_features = {k: ft for k, ft in features.items() if ft.type is FeatureType.ACTION}
    config.input_features = {k: ft for k, ft in features.items() if k not in config.output_features}
    return config


def test_get_policy_and_config_classes():
    # LeRobot's test_get_policy_and_config_classes, verbatim in substance.
    policy_cls = get_policy_class("get")
    config = make_policy_config("get")
    assert policy_cls is GETPolicy and policy_cls.name == "get" and isinstance(config, GETConfig)
    annotation = inspect.signature(policy_cls.__init__).parameters["config"].annotation
    assert inspect.isclass(annotation), f"GETPolicy.__init__'s config annotation is {annotation!r}, not a class"
    assert issubclass(config.__class__, annotation)


def test_make_policy_from_the_env_config_acts():
    policy = make_policy(make_policy_config("get", device="cpu", preset="small"), env_cfg=LeapCubeEnv(hand="139"))
    assert isinstance(policy, GETPolicy)
    assert set(policy.config.input_features) == {k for k in FEATURES if k != "action"}
    pre, post = make_pre_post_processors(policy.config)
    frame = {key: torch.zeros(1, *f["shape"]) for key, f in FEATURES.items() if key != "action"}
    frame["observation.joint_mask"][:] = 1.0
    frame["observation.hand_index"][:] = 139.0
    with torch.no_grad():
        action = post(policy.select_action(pre(frame)))
    assert action.shape == (1, 16) and torch.isfinite(action).all()


def test_save_and_load_pretrained(tmp_path):
    # LeRobot's test_save_and_load_pretrained: the loaded parameters equal the saved ones exactly.
    torch.manual_seed(0)
    config = _config()
    policy = get_policy_class("get")(config)
    policy.save_pretrained(tmp_path)
    loaded = get_policy_class("get").from_pretrained(tmp_path, config=config)
    torch.testing.assert_close(list(policy.parameters()), list(loaded.parameters()), rtol=0, atol=0)
    reloaded = GETPolicy.from_pretrained(tmp_path)  # and from the saved config.json alone
    assert reloaded.config.input_features == config.input_features
    torch.testing.assert_close(list(policy.parameters()), list(reloaded.parameters()), rtol=0, atol=0)
