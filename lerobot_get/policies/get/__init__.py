"""GETPolicy (``--policy.type=get``): configuration, model and processors, LeRobot's layout."""

from lerobot_get.policies.get.configuration_get import ABLATIONS, PRESETS, GETConfig
from lerobot_get.policies.get.modeling_get import GETModel, GETPolicy
from lerobot_get.policies.get.processor_get import make_get_pre_post_processors
from lerobot_get.policies.get.structure import GraphAttentionBias

__all__ = ["ABLATIONS", "PRESETS", "GETConfig", "GETModel", "GETPolicy", "GraphAttentionBias",
           "make_get_pre_post_processors"]
