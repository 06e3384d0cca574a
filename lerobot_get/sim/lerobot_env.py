"""``--env.type=leap_cube``: the gymnasium env as a LeRobot ``EnvConfig`` (``lerobot-eval``, eval in training)."""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.configs import FeatureType, PolicyFeature
from lerobot.envs.configs import EnvConfig
from lerobot.utils.constants import ACTION

from lerobot_get.conventions import ACTION_SHAPE, ENV_KEYS, FPS, OBSERVATION_FEATURES
from lerobot_get.sim.gym_env import REWARDS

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
    """In-hand cube z-rotation on one LEAP hand variant (``hand``: a family id or a user hand name).
    ``reward="deg_per_s"`` makes lerobot-eval's ``avg_sum_reward`` the paper's metric per episode (deg/s)."""

    task: str | None = GYM_TASK
    fps: int = FPS
    hand: str = "001"
    physics: str = "fast"
    randomize: bool = True
    episode_length: int = 400
    render_mode: str = "rgb_array"
    reward: str = "task"                  # "task" (the RL reward) or "deg_per_s"
    features: dict[str, PolicyFeature] = field(default_factory=_features)
    features_map: dict[str, str] = field(default_factory=_features_map)

    def __post_init__(self):
        if self.reward not in REWARDS:
            raise ValueError(f"--env.reward must be one of {', '.join(REWARDS)}, got {self.reward!r}")

    @property
    def package_name(self) -> str:
        return GYM_NAMESPACE

    @property
    def gym_kwargs(self) -> dict:
        return {"hand": self.hand, "physics": self.physics, "randomize": self.randomize,
                "episode_steps": self.episode_length, "render_mode": self.render_mode,
                "max_episode_steps": self.episode_length, "reward": self.reward}
