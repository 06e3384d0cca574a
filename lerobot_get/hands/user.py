"""User-described hands: a YAML (joints removed, links extended, relative to LEAP v1) or a LEAP-derived URDF.

``add_user_hand`` validates the description, gives the hand its name as id and writes its spec,
URDF and MJCF under ``$LEROBOT_GET_HOME/hands/<name>/`` in one atomic rename (nothing half-written).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import yaml
from trimesh.transformations import euler_from_matrix

from lerobot_get.errors import HandError
from lerobot_get.files import umask
from lerobot_get.hands.assembly import assemble, finger_chain
from lerobot_get.hands.base import LONG, MOTOR_IDS, base_hand
from lerobot_get.hands.codes import hand_code
from lerobot_get.hands.spec import NAME_RE, Hand, Joint, Link, hand_from_parts
from lerobot_get.paths import user_home

YAML_KEYS = {"name", "description", "removed_joints", "extended_links"}
SPEC_FILE = "hand.json"


def hands_dir() -> Path:
    """Where user hands live.

    Returns:
        ``$LEROBOT_GET_HOME/hands`` (default ``~/.cache/lerobot_get/hands``), not created here.
    """
    return user_home() / "hands"


def user_hand_names() -> list[str]:
    """The user hands added on this machine.

    Returns:
        The names of the folders under :func:`hands_dir` that hold a ``hand.json``, sorted (none: empty).
    """
    root = hands_dir()
    return sorted(p.name for p in root.iterdir() if (p / SPEC_FILE).is_file()) if root.is_dir() else []


def load_user_hand(name: str) -> Hand:
    """A user hand added earlier with :func:`add_user_hand`.

    Args:
        name: the hand's name (lowercase letters, digits, '_' or '-').

    Returns:
        The :class:`Hand` read from ``hands_dir()/<name>/hand.json``.

    Raises:
        HandError: no such hand, or its ``hand.json`` is unreadable.
    """
    path = hands_dir() / name / SPEC_FILE
    if not NAME_RE.match(name) or not path.is_file():
        known = user_hand_names()
        hint = f" (user hands: {', '.join(known)})" if known else ""
        raise HandError(f"unknown hand {name!r}: not a GET-Zero id (001-633) nor a user-added hand{hint}")
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise HandError(f"{path}: unreadable hand spec ({e})") from None
    return Hand.from_dict(data, hand_id=name)


def _finger_options(finger: str) -> list[list[str]]:
    chain = base_hand().fingers[finger].chain
    options = [list(o) for o in base_hand().chains[chain]]
    return options + ([[]] if [] not in options else [])


def hand_from_yaml(data: dict, name: str, source: str) -> Hand:
    """A hand from a YAML description relative to LEAP v1.

    Args:
        data: the parsed YAML: ``removed_joints`` (motor ids 0-15; each finger may lose exactly one of
            GET-Zero's link sequences), ``extended_links`` (link names, each 1.5 cm longer), optional
            ``name`` and ``description``.
        name: the hand's id.
        source: the file name, for error messages.

    Returns:
        The assembled :class:`Hand`.

    Raises:
        HandError: an unknown key, motor id or link, or a removal that leaves a gap in a finger.
    """
    base = base_hand()
    unknown = set(data) - YAML_KEYS
    if unknown:
        raise HandError(f"{source}: unknown key(s) {', '.join(sorted(unknown))} "
                        f"(allowed: {', '.join(sorted(YAML_KEYS))})")
    removed = {str(j) for j in _list(data, "removed_joints", source)}
    bad = sorted(removed - set(MOTOR_IDS), key=str)
    if bad:
        raise HandError(f"{source}: removed_joints {', '.join(bad)} are not LEAP motor ids (0-15)")
    chains = {}
    for finger, cfg in base.fingers.items():
        kept = [j for j in cfg.joints if j not in removed]
        for option in _finger_options(finger):
            if [j.name for j in finger_chain(finger, option, set())[0]] == kept:
                chains[finger] = option
                break
        else:
            allowed = [sorted(set(cfg.joints) - {j.name for j in finger_chain(finger, o, set())[0]}, key=int)
                       for o in _finger_options(finger)]
            gone = sorted(set(cfg.joints) & removed, key=int)
            raise HandError(f"{source}: removing joints {gone} from the {finger} finger leaves a gap; "
                            f"a LEAP {finger} finger can lose exactly one of {allowed}")
    extended = set()
    for link in _list(data, "extended_links", source):
        stem = str(link).removesuffix(LONG)
        kind, _, _ = base.kind_of_link(stem)
        if kind not in base.extendable:
            raise HandError(f"{source}: link {stem!r} cannot be extended (only {', '.join(base.extendable)})")
        extended.add(stem)
    return assemble(name, chains, extended, str(data.get("description") or f"user hand from {Path(source).name}"))


def _list(data: dict, key: str, source: str) -> list:
    value = data.get(key)
    if value is None:
        return []
    if not isinstance(value, list):
        raise HandError(f"{source}: {key} must be a list, e.g. {key}: [3, 7], got {value!r}")
    return value


def hand_from_urdf_text(text: str, name: str, source: str) -> Hand:
    """A hand from a LEAP-derived URDF, its kinematics taken as written.

    Args:
        text: the URDF XML (links named like LEAP's, optionally ``_long``; revolute joints named by motor id,
            each with ``<limit lower upper>`` in rad).
        name: the hand's id.
        source: the file name, for error messages.

    Returns:
        The :class:`Hand`.

    Raises:
        HandError: a joint that is not revolute or has no limits, or a hand that fails the spec's checks.
    """
    from lerobot_get.hands.urdf import load_urdf

    robot = load_urdf(text, source).robot
    base = base_hand()
    joints = []
    for j in robot.joints:
        if j.type != "revolute":
            raise HandError(f"{source}: joint {j.name!r} is {j.type}; a LEAP hand has revolute joints only")
        if j.limit is None or j.limit.lower is None or j.limit.upper is None:
            raise HandError(f"{source}: joint {j.name!r} has no <limit lower upper>")
        origin = np.eye(4) if j.origin is None else np.asarray(j.origin)
        rpy = euler_from_matrix(origin, "sxyz")  # URDF rpy: static x, y, z
        axis = base.joint_axis if j.axis is None else tuple(float(a) for a in j.axis)
        joints.append(Joint(str(j.name), j.parent, j.child, tuple(float(v) for v in origin[:3, 3]),
                            tuple(float(v) for v in rpy), axis, float(j.limit.lower), float(j.limit.upper)))
    links = []
    for link in robot.links:
        kind, _, extended = base.kind_of_link(link.name)
        links.append(Link(link.name, kind, extended))
    return hand_from_parts(name, joints, links, f"user hand from {Path(source).name}")


def read_hand_file(path: str | Path, name: str | None = None) -> Hand:
    """Validate a YAML or URDF hand description into a Hand (writes nothing).

    Args:
        path: a ``.yaml`` or ``.urdf`` file (a file starting with ``<`` is read as URDF).
        name: the hand's id; default the YAML's ``name`` or the URDF file's stem, lowercased.

    Returns:
        The :class:`Hand`.

    Raises:
        HandError: unreadable file, invalid YAML or name, or an invalid description.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise HandError(f"{path}: cannot read ({e.strerror if isinstance(e, OSError) else e})") from None
    if path.suffix.lower() == ".urdf" or text.lstrip().startswith("<"):
        hand_name = name or path.stem.lower()
        _check_name(hand_name, str(path))
        return hand_from_urdf_text(text, hand_name, str(path))
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise HandError(f"{path}: not valid YAML ({str(e).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise HandError(f"{path}: expected a YAML mapping with name / removed_joints / extended_links")
    hand_name = name or data.get("name")
    if hand_name is None:
        raise HandError(f"{path}: missing 'name' (or pass --name)")
    _check_name(str(hand_name), str(path))
    return hand_from_yaml(data, str(hand_name), str(path))


def _check_name(name: str, source: str) -> None:
    if not NAME_RE.match(name):
        raise HandError(f"{source}: hand name {name!r} must be lowercase letters, digits, '_' or '-', "
                        "starting with a letter")


def add_user_hand(path: str | Path, name: str | None = None, force: bool = False) -> tuple[Hand, Path]:
    """Validate a hand description and install it for every command (``lerobot-get hand add``).

    Args:
        path: a YAML or LEAP-derived URDF file (see :func:`read_hand_file`).
        name: the hand's id; default the description's.
        force: replace a user hand of the same name.

    Returns:
        ``(hand, folder)``: the :class:`Hand` and ``hands_dir()/<name>/``, holding ``hand.json``,
        ``<name>.urdf`` and ``<name>.xml``, written in one atomic step.

    Raises:
        HandError: an invalid description, a name that exists (without ``force``), or one whose hand code
            another user hand already has.
    """
    from lerobot_get.hands.mjcf import mjcf_text
    from lerobot_get.hands.urdf import urdf_text

    hand = read_hand_file(path, name)
    target = hands_dir() / hand.id
    if target.exists() and not force:
        raise HandError(f"hand {hand.id!r} already exists at {target} (use --force to replace it)")
    clash = [other for other in user_hand_names() if other != hand.id and hand_code(other) == hand_code(hand.id)]
    if clash:  # its frames and a dataset's or policy's hand bank could not tell the two apart
        raise HandError(f"hand name {hand.id!r} travels as hand code {hand_code(hand.id)}, which user hand "
                        f"{clash[0]!r} already has: choose another name (--name)")
    hands_dir().mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{hand.id}-", dir=hands_dir()))
    try:
        staging.chmod(0o777 & ~umask())  # mkdtemp makes 0700
        (staging / SPEC_FILE).write_text(json.dumps(hand.to_dict(), indent=1))
        (staging / f"{hand.id}.urdf").write_text(urdf_text(hand))
        (staging / f"{hand.id}.xml").write_text(mjcf_text(hand))
        if target.exists():
            shutil.rmtree(target)
        os.replace(staging, target)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return hand, target
