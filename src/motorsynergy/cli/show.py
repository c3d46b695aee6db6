"""``motorsynergy show ID -o file.png``: render a still image of an environment headlessly."""

from __future__ import annotations

import argparse

from motorsynergy.cli._agents import add_agent_flags, env_overrides

__all__ = ["DESCRIPTION", "HELP", "add_arguments", "handle"]

HELP = "render a still image of an environment (EGL, falling back to OSMesa)"
DESCRIPTION = (
    "Reset an environment, optionally step it with zero actions, and save one frame "
    "(PNG, JPEG, ... by the file's suffix). The camera frames the body; see docs/bodies.md."
)

# = motorsynergy.tasks.camera.VIEWS, not imported so that --help stays fast
_CAMERAS = "side, three-quarter, top, tracking"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("env_id", metavar="ID", help="registered id or family name")
    parser.add_argument("-o", "--output", required=True, help="image file to write (.png, .jpg, .webp, ...)")
    parser.add_argument("--width", type=int, default=480)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--steps", type=int, default=0, help="zero-action steps before the frame")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--camera", metavar="VIEW",
                        help=f"one of {_CAMERAS} (default: tracking, the body's own view)")
    add_agent_flags(parser)


def handle(args: argparse.Namespace) -> int:
    import inspect

    from motorsynergy.errors import MotorsynergyError
    from motorsynergy.tasks import resolve
    from motorsynergy.tasks.camera import check_view
    from motorsynergy.tasks.media import check_image_path
    from motorsynergy.tasks.render import render_still, render_still_headless

    overrides = env_overrides(args)
    # the still's own keywords (render_still's): a --set of one of them is refused, not passed twice
    own = {p.name for p in inspect.signature(render_still).parameters.values() if p.kind is p.KEYWORD_ONLY}
    clash = sorted(set(overrides) & own)
    if clash:
        raise MotorsynergyError(f"--set {clash[0]}=... is an option of the image, not a parameter of the env",
                                where="--set", fix=f"use --{clash[0]} instead")
    resolve(args.env_id)  # an unknown id fails here, with the closest ids
    if args.camera is not None:
        check_view(args.camera)
    check_image_path(args.output)
    path, backend = render_still_headless(
        args.env_id, args.output, agents=args.agents, width=args.width, height=args.height, steps=args.steps,
        seed=args.seed, camera=args.camera, **overrides)
    print(f"wrote {path} ({args.width}x{args.height}, {backend})")
    return 0
