"""What the stage modules of the CLI share."""

from __future__ import annotations

import contextlib

from lerobot_get.errors import LerobotGetError
from lerobot_get.hands import all_ids, get_hand


def hand_ids(ids: list[str]) -> list[str]:
    """Hand ids as given (or ``all``), each once: a hand named twice would be collected, trained or
    exported twice (``--hands 001 1`` names hand 001 twice)."""
    if ids == ["all"]:
        return all_ids()
    seen: dict[str, str] = {}
    for given in ids:
        hand_id = get_hand(given).id
        if hand_id in seen:
            raise LerobotGetError(f"hand {hand_id} is given twice ({seen[hand_id]!r} and {given!r}); "
                                  "name each hand once")
        seen[hand_id] = given
    return list(seen)


@contextlib.contextmanager
def config_errors():
    """A config's ``ValueError`` (its ``__post_init__`` names the bad flag) -> the CLI's one-line error.

    The package's own errors pass unchanged (they are ValueErrors too, and already one line)."""
    try:
        yield
    except LerobotGetError:
        raise
    except ValueError as e:
        raise LerobotGetError(str(e)) from None


def add_ray_argument(parser) -> None:
    """``--ray ADDRESS``: the independent jobs of a command as Ray tasks (:func:`lerobot_get.jobs.run_jobs`)."""
    parser.add_argument("--ray", metavar="ADDRESS",
                        help="run the independent jobs as Ray tasks: 'auto' joins the cluster `ray start` runs on this "
                             "machine, or give its address (HOST:PORT); paths must be the same on every worker "
                             "(a shared filesystem); needs pip install 'lerobot_policy_get[ray]'")
