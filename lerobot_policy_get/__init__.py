"""Entry point LeRobot discovers: every ``lerobot-*`` CLI imports installed distributions whose name
starts with ``lerobot_policy_`` (see ``lerobot.utils.import_utils.register_third_party_plugins``).

Importing it registers everything ``lerobot_get`` adds to LeRobot (policy, env, robot) as they land.
"""

import lerobot_get.policies.get  # noqa: F401  (registers --policy.type=get)
import lerobot_get.robots  # noqa: F401  (registers --robot.type=leap_hand)
import lerobot_get.robots.config_leap_hand_leader  # noqa: F401  (registers --teleop.type=leap_hand_leader)
import lerobot_get.sim.lerobot_env  # noqa: F401  (registers --env.type=leap_cube)
from lerobot_get import __version__

__all__ = ["__version__"]
