"""The package's errors: one base, one subclass per stage; each message is one line for the user.

``lerobot-get`` prints any :class:`LerobotGetError` as ``lerobot-get: error: <message>`` (exit 2).
They are ``ValueError`` s, so callers that caught ``ValueError`` (or ``HandError``, for hand
problems) keep working.
"""


class LerobotGetError(ValueError):
    """Something the user gave (a flag, a file, a folder) that cannot be used; the message says what."""


class HandError(LerobotGetError):
    """A hand id, spec file or description that cannot be used."""


class SimError(LerobotGetError):
    """The simulator cannot set up a hand's task (e.g. its grasp cache)."""


class ExpertError(LerobotGetError):
    """A per-hand expert (a training run, a checkpoint, a manifest, a farm) that cannot be used."""


class DemoError(LerobotGetError):
    """A demo dataset (or a collection into one) that cannot be used; the message names the file."""


class RobotError(LerobotGetError):
    """A robot (the LEAP hand on its serial port) that cannot be reached or used."""


class ActionError(LerobotGetError):
    """A policy's action that cannot become a target (NaN or inf): the policy is broken, nothing is sent."""
