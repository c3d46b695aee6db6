"""Still images of an environment, rendered headlessly (EGL, falling back to OSMesa).

``render_still`` renders in this process with whatever OpenGL backend ``MUJOCO_GL``
selected when mujoco was imported. :func:`render_still_headless` runs it in a child
process with ``MUJOCO_GL=egl`` and, if that fails, ``MUJOCO_GL=osmesa`` — the
backend is fixed at mujoco's import, so a fallback needs a fresh process.
"""

from __future__ import annotations

import os
import struct
import subprocess
import sys
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.fileio import atomic_write_bytes

__all__ = ["BACKENDS", "render_still", "render_still_headless", "write_png"]

#: Headless OpenGL backends tried in order.
BACKENDS = ("egl", "osmesa")


def write_png(path: str | os.PathLike[str], image: np.ndarray) -> Path:
    """Write an (H, W, 3) uint8 image as an 8-bit RGB PNG (atomically, no imaging library needed)."""
    image = np.ascontiguousarray(image, dtype=np.uint8)
    if image.ndim != 3 or image.shape[2] != 3:
        raise MotorsynergyError(f"image must be (H, W, 3), got {image.shape}", where=str(path))
    h, w, _ = image.shape
    raw = b"".join(b"\x00" + image[row].tobytes() for row in range(h))

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")
    return atomic_write_bytes(path, png)


def render_still(
    env_id: str,
    path: str | os.PathLike[str],
    *,
    width: int = 480,
    height: int = 480,
    steps: int = 0,
    seed: int = 0,
    **overrides: Any,
) -> Path:
    """Reset ``env_id`` with ``seed``, take ``steps`` zero-action steps, save one frame as a PNG."""
    from motorsynergy.tasks.registry import make

    env = make(env_id, render_mode="rgb_array", width=width, height=height, **overrides)
    try:
        env.reset(seed=seed)
        zero = np.zeros(env.action_space.shape)
        for _ in range(steps):
            env.step(zero)
        frame = env.render()
    finally:
        env.close()
    return write_png(path, frame)


def render_still_headless(
    env_id: str,
    path: str | os.PathLike[str],
    *,
    width: int = 480,
    height: int = 480,
    steps: int = 0,
    seed: int = 0,
    overrides: dict[str, Any] | None = None,
    agents: str | os.PathLike[str] | None = None,
    timeout: float = 120.0,
) -> tuple[Path, str]:
    """:func:`render_still` in a child process, EGL first, then OSMesa; returns (path, backend used).

    ``agents`` is a JSON file of user agents (:func:`~motorsynergy.tasks.load_agents`) the child registers first.
    """
    import json

    args = json.dumps(
        {
            "env_id": env_id,
            "path": str(path),
            "width": width,
            "height": height,
            "steps": steps,
            "seed": seed,
            "overrides": overrides or {},
            "agents": str(agents) if agents else None,
        }
    )
    wanted = os.environ.get("MUJOCO_GL", "").lower()
    order = [wanted] + [b for b in BACKENDS if b != wanted] if wanted in BACKENDS else list(BACKENDS)
    errors = []
    for backend in order:
        env = dict(os.environ, MUJOCO_GL=backend)
        env.pop("PYOPENGL_PLATFORM", None)
        out = subprocess.run(
            [sys.executable, "-m", "motorsynergy.tasks.render", args],
            capture_output=True,
            text=True,
            env=env,
            timeout=timeout,
        )
        if out.returncode == 0:
            return Path(path), backend
        tail = (out.stderr or out.stdout).strip().splitlines()
        errors.append(f"{backend}: {tail[-1] if tail else 'failed'}")
    raise MotorsynergyError(
        "headless rendering failed with every backend (" + "; ".join(errors) + ")",
        where=str(path),
        fix="install EGL (libegl1 libegl-mesa0 libgl1-mesa-dri) or OSMesa (libosmesa6)",
    )


def _main(argv: list[str]) -> int:
    import json

    args = json.loads(argv[0])
    if args.get("agents"):
        from motorsynergy.tasks.registry import load_agents

        load_agents(args["agents"])
    render_still(
        args["env_id"],
        args["path"],
        width=args["width"],
        height=args["height"],
        steps=args["steps"],
        seed=args["seed"],
        **args["overrides"],
    )
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
