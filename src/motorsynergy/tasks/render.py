"""Still images of an environment, rendered headlessly (EGL, falling back to OSMesa).

``render_still`` renders in this process with whatever OpenGL backend ``MUJOCO_GL``
selected when mujoco was imported. :func:`render_still_headless` runs it in a child
process with ``MUJOCO_GL=egl`` and, if that fails, ``MUJOCO_GL=osmesa`` — the
backend is fixed at mujoco's import, so a fallback needs a fresh process.
:func:`run_headless` is that mechanism for any job (``motorsynergy play`` uses it too):
the child first opens an OpenGL context, so "no backend" and "bad input" are told apart,
and a :class:`MotorsynergyError` raised in the child is raised again here, unchanged.

Cameras and the floor and wall context: :mod:`motorsynergy.tasks.camera`; file formats:
:mod:`motorsynergy.tasks.media`.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.tasks.media import check_image_path, write_image

__all__ = ["BACKENDS", "headless_main", "render_still", "render_still_headless", "run_headless", "write_png"]

#: Headless OpenGL backends tried in order.
BACKENDS = ("egl", "osmesa")

_ERROR_TAG = "MOTORSYNERGY_ERROR "  # a child's MotorsynergyError, as JSON on one stderr line
_NO_GL_TAG = "MOTORSYNERGY_NO_GL "  # why a child could not open an OpenGL context, on one stderr line
_NO_GL = 3  # exit status of a child that could not open an OpenGL context
_BAD_INPUT = 2  # exit status of a child that raised MotorsynergyError
_FIX_GL = ("install EGL (apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri) "
           "or OSMesa (apt-get install libosmesa6)")


def write_png(path: str | os.PathLike[str], image: np.ndarray) -> Path:
    """Write an (H, W, 3) uint8 image as a PNG (atomically); kept for callers of earlier versions."""
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise MotorsynergyError(f"write_png writes .png files, got {path.name!r}", where=str(path),
                                fix="use write_image for other formats")
    return write_image(path, image)


def render_still(
    env_id: str,
    path: str | os.PathLike[str],
    *,
    width: int = 480,
    height: int = 480,
    steps: int = 0,
    seed: int = 0,
    camera: str | None = None,
    **overrides: Any,
) -> Path:
    """Reset ``env_id`` with ``seed``, take ``steps`` zero-action steps, save one frame (format by suffix).

    ``camera`` is one of :data:`motorsynergy.tasks.camera.VIEWS` (default: the body's tracking view).
    """
    from motorsynergy.tasks.camera import Framer, check_view, default_view
    from motorsynergy.tasks.registry import make

    check_image_path(path)
    if camera is not None:
        check_view(camera)
    env = make(env_id, **overrides)
    try:
        env.reset(seed=seed)
        zero = np.zeros(env.action_space.shape)
        base = env.unwrapped
        body = getattr(getattr(base, "task_info", None), "body", None)
        with Framer(base.model, view=camera or default_view(body), body=body, width=width, height=height) as f:
            f.reframe(base.data)
            for _ in range(steps):
                env.step(zero)
            frame = f.render(base.data)
    finally:
        env.close()
    return write_image(path, frame)


def run_headless(module: str, payload: dict[str, Any], *, timeout: float | None = None,
                 where: str = "rendering") -> str:
    """Run ``python -m module <payload as JSON>`` with EGL, then OSMesa; return the backend that worked.

    The child's main must be :func:`headless_main`. Its stdout goes to this process's stdout.

    Raises
    ------
    MotorsynergyError
        The child's own error (bad input: raised again as it was, no other backend is tried), or,
        when no backend could render, one naming what failed with each.
    """
    wanted = os.environ.get("MUJOCO_GL", "").lower()
    order = [wanted] + [b for b in BACKENDS if b != wanted] if wanted in BACKENDS else list(BACKENDS)
    errors = []
    for backend in order:
        env = dict(os.environ, MUJOCO_GL=backend)
        env.pop("PYOPENGL_PLATFORM", None)
        try:
            out = subprocess.run([sys.executable, "-m", module, json.dumps(payload)], stdout=None,
                                 stderr=subprocess.PIPE, text=True, env=env, timeout=timeout)
        except subprocess.TimeoutExpired as exc:
            raise MotorsynergyError(f"rendering with {backend} took longer than {timeout:.0f} s", where=where,
                                    fix="render fewer steps or a smaller image") from exc
        if out.returncode == 0:
            if errors:  # say what failed before the fallback worked
                print(f"note: rendered with {backend} after " + "; ".join(errors), file=sys.stderr)
            return backend
        lines = (out.stderr or "").strip().splitlines()
        tagged = [line for line in lines if line.startswith(_ERROR_TAG)]
        if out.returncode == _BAD_INPUT and tagged:
            fields = json.loads(tagged[-1][len(_ERROR_TAG):])
            raise MotorsynergyError(fields["what"], where=fields.get("where"), fix=fields.get("fix"))
        no_gl = [line[len(_NO_GL_TAG):] for line in lines if line.startswith(_NO_GL_TAG)]
        reason = no_gl[-1] if no_gl else lines[-1] if lines else f"exit status {out.returncode}"
        errors.append(f"{backend}: {reason}")
    raise MotorsynergyError("headless rendering failed with every backend (" + "; ".join(errors) + ")",
                            where=where, fix=_FIX_GL)


def headless_main(job: Callable[[dict[str, Any]], Any], argv: list[str]) -> int:
    """Main of a :func:`run_headless` child: open an OpenGL context, then run ``job(payload)``.

    Exit status 0 done, 2 a :class:`MotorsynergyError` (as JSON on stderr), 3 no OpenGL context.
    """
    try:
        import mujoco

        context = mujoco.GLContext(16, 16)
        context.make_current()
        context.free()
    except Exception as exc:
        print(f"{_NO_GL_TAG}{type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
        return _NO_GL
    try:
        job(json.loads(argv[0]))
    except MotorsynergyError as exc:
        print(_ERROR_TAG + json.dumps({"what": exc.what, "where": exc.where, "fix": exc.fix}), file=sys.stderr)
        return _BAD_INPUT
    return 0


def render_still_headless(
    env_id: str,
    path: str | os.PathLike[str],
    *,
    agents: str | os.PathLike[str] | None = None,
    timeout: float = 120.0,
    **options: Any,
) -> tuple[Path, str]:
    """:func:`render_still` in a child process, EGL first, then OSMesa; returns (path, backend used).

    ``options`` are :func:`render_still`'s keywords, passed on as they are (``width``, ``height``, ``steps``,
    ``seed``, ``camera`` and the env's own keywords; JSON values). ``agents`` is a JSON file of user agents
    (:func:`~motorsynergy.tasks.load_agents`) the child registers first.
    """
    payload = {"env_id": env_id, "path": str(path), "agents": str(agents) if agents else None, "options": options}
    backend = run_headless("motorsynergy.tasks.render", payload, timeout=timeout, where=str(path))
    return Path(path), backend


def _still_job(args: dict[str, Any]) -> None:
    if args["agents"]:
        from motorsynergy.tasks.registry import load_agents

        load_agents(args["agents"])
    render_still(args["env_id"], args["path"], **args["options"])


if __name__ == "__main__":
    sys.exit(headless_main(_still_job, sys.argv[1:]))
