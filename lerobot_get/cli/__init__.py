"""``lerobot-get``: the package's command line, one module per stage (hand, sim, bench, expert, demos,
experiment, eval), each adding its own parser and handlers."""

from __future__ import annotations

import argparse
import logging
import sys

from lerobot_get.cli import bench, demos, evaluate, experiment, expert, hand, policy, sim
from lerobot_get.errors import LerobotGetError

STAGES = (hand, bench, sim, expert, demos, policy, experiment, evaluate)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="lerobot-get",
                                     description="GET-Zero on LEAP hand variants, as a LeRobot plugin.")
    sub = parser.add_subparsers(dest="group", required=True)
    for stage in STAGES:
        stage.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    # Importing lerobot.datasets warns at length when torchcodec lacks FFmpeg; our datasets have no video.
    logging.getLogger("lerobot.utils.import_utils").setLevel(logging.ERROR)
    try:
        args.func(args)
    except LerobotGetError as e:  # every stage's error (HandError, ExpertError, DemoError, ...)
        print(f"lerobot-get: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:  # an expert training checkpoints before it raises TrainingPaused (its message)
        command = " ".join(str(part) for part in (args.group, getattr(args, "command", None)) if part)
        resume = getattr(args, "on_interrupt", None)
        print(f"lerobot-get: interrupted: {str(e) or f'{command} stopped'}"
              + (f"; {resume(args)}" if resume and not str(e) else ""), file=sys.stderr)
        return 130
    except BrokenPipeError:  # `lerobot-get hand show all --json | head` (before OSError: it is one)
        sys.stderr.close()
    except OSError as e:  # e.g. an --out folder that cannot be written
        print(f"lerobot-get: error: {e.filename or ''}: {e.strerror or e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
