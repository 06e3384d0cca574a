"""Entry point LeRobot discovers: every ``lerobot-*`` CLI imports installed distributions whose name
starts with ``lerobot_policy_`` (see ``lerobot.utils.import_utils.register_third_party_plugins``).

Importing it registers everything ``lerobot_get`` adds to LeRobot (policy, env, robot) as they land, and
makes the errors ``lerobot_get`` raises inside a LeRobot CLI print as one line (:func:`one_line_errors`).
"""

import sys
from pathlib import Path

import lerobot_get.policies.get  # noqa: F401  (registers --policy.type=get)
import lerobot_get.robots  # noqa: F401  (registers --robot.type=leap_hand)
import lerobot_get.robots.config_leap_hand_leader  # noqa: F401  (registers --teleop.type=leap_hand_leader)
import lerobot_get.sim.lerobot_env  # noqa: F401  (registers --env.type=leap_cube)
from lerobot_get import __version__
from lerobot_get.errors import LerobotGetError

__all__ = ["__version__"]

PACKAGE = Path(lerobot_get.__file__).resolve().parent


def ours(error: BaseException) -> BaseException | None:
    """The outermost exception in ``error``'s chain that ``lerobot_get`` raised for the user: a
    :class:`LerobotGetError`, or a ``ValueError`` / ``TypeError`` raised by ``lerobot_get``'s own code (a
    config's ``__post_init__``); None when the chain holds none (a bug, LeRobot's own error)."""
    seen = set()
    while error is not None and id(error) not in seen:
        seen.add(id(error))
        if isinstance(error, LerobotGetError):
            return error
        if isinstance(error, (ValueError, TypeError)) and error.__traceback__ is not None:
            frame = error.__traceback__
            while frame.tb_next is not None:
                frame = frame.tb_next
            if Path(frame.tb_frame.f_code.co_filename).resolve().is_relative_to(PACKAGE):
                return error
        error = error.__cause__ or (None if error.__suppress_context__ else error.__context__)
    return None


def one_line_errors(previous=sys.excepthook):
    """An excepthook for LeRobot's CLIs: a bad ``--robot.*`` / ``--env.*`` setting, an unknown hand, a robot
    that refuses to move end the command as ``<command>: error: <message>`` (exit 1) instead of draccus's
    or LeRobot's chained tracebacks around our message; anything else goes to ``previous`` untouched."""

    def hook(kind, error, traceback):
        found = ours(error)
        if found is None:
            return previous(kind, error, traceback)
        message = " ".join(str(found).split()) or type(found).__name__
        print(f"{Path(sys.argv[0]).name}: error: {message}", file=sys.stderr)

    return hook


sys.excepthook = one_line_errors()
