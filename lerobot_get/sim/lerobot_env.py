"""``--env.type=leap_cube``: the gymnasium env as a LeRobot ``EnvConfig`` (``lerobot-eval``, eval in training)."""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.configs import FeatureType, PolicyFeature
from lerobot.envs.configs import EnvConfig
from lerobot.utils.constants import ACTION

from lerobot_get.conventions import ACTION_SHAPE, ENV_KEYS, FPS, OBSERVATION_FEATURES

GYM_NAMESPACE = "lerobot_get"
GYM_TASK = "LeapCubeRotate-v0"


def _features() -> dict[str, PolicyFeature]:
    return {ACTION: PolicyFeature(type=FeatureType.ACTION, shape=ACTION_SHAPE),
            **{key: PolicyFeature(type=FeatureType.STATE, shape=OBSERVATION_FEATURES[schema_key])
               for key, schema_key in ENV_KEYS.items()}}


def _features_map() -> dict[str, str]:
    return {ACTION: ACTION, **ENV_KEYS}


@EnvConfig.register_subclass("leap_cube")
@dataclass
class LeapCubeEnv(EnvConfig):
    """In-hand cube z-rotation on one LEAP hand variant (``hand``: a family id or a user hand name)."""

    task: str | None = GYM_TASK
    fps: int = FPS
    hand: str = "001"
    physics: str = "fast"
    randomize: bool = True
    episode_length: int = 400
    render_mode: str = "rgb_array"
    features: dict[str, PolicyFeature] = field(default_factory=_features)
    features_map: dict[str, str] = field(default_factory=_features_map)

    @property
    def package_name(self) -> str:
        return GYM_NAMESPACE

    @property
    def gym_kwargs(self) -> dict:
        return {"hand": self.hand, "physics": self.physics, "randomize": self.randomize,
                "episode_steps": self.episode_length, "render_mode": self.render_mode,
                "max_episode_steps": self.episode_length}
