"""``motorsynergy play RUN``: render a trained policy into a video, headlessly."""

from __future__ import annotations

import argparse

from motorsynergy.cli._options import Options, build
from motorsynergy.rollouts.config import PlayConfig

__all__ = ["DESCRIPTION", "HELP", "OPTIONS", "add_arguments", "handle"]

HELP = "render a checkpoint's policy into an MP4 or GIF (EGL, falling back to OSMesa)"
DESCRIPTION = (
    "Run the deterministic policy of one checkpoint for a few episodes and save every step "
    "as a video frame. Episode i starts from the reset seed the collection recorded for it, so the "
    "video shows the episodes that were analysed. Default output: RUN/videos/<epoch>.mp4 (.gif when no "
    "MP4 encoder is installed; pip install \"motorsynergy[video]\" adds one). See docs/pipeline.md."
)

#: The flags of :class:`PlayConfig` (``--checkpoint`` for its ``epoch``).
OPTIONS = Options(PlayConfig, rename={"epoch": "checkpoint"})


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run", metavar="RUN", help="run folder results/<experiment>/<env-id>/<algo>/seed-<k>, "
                        "or one of its checkpoint folders")
    parser.add_argument("-o", "--output", help="video file (.mp4 or .gif); default RUN/videos/<epoch:06d>.mp4")
    OPTIONS.add_to(parser, "what to record")


def handle(args: argparse.Namespace) -> int:
    from motorsynergy.rollouts.video import plan_play, play_headless

    config = build(PlayConfig, OPTIONS.values(args), where="command line")
    plan = plan_play(args.run, args.output, config)
    print(f"playing epoch {plan.epoch} of {plan.run_dir} ({plan.env_id}) into {plan.output}", flush=True)
    backend = play_headless(plan)
    print(f"wrote {plan.output} ({config.width}x{config.height}, {backend})")
    return 0
