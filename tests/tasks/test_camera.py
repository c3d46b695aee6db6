"""Cameras that frame each body family, the floor/wall context, and image/video files.

The framing is checked against an independent projection: the OpenGL camera MuJoCo drew
with (``scene.camera[0]``: position, forward, up, frustum) must see every bounding point of
the body inside its frustum, for every view of every family; and a segmentation render must
show body pixels, none on the image border.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from motorsynergy.errors import MotorsynergyError
from motorsynergy.tasks import make
from motorsynergy.tasks.camera import VIEWS, Framer, bounding_points, check_view, travels
from motorsynergy.tasks.media import VideoWriter, check_video_path, write_image

FAMILIES = ("HalfCheetah-Energy0-v0", "FullCheetah-Energy0-v0", "AntRun-Energy0-v0", "VA-Energy0-v0",
            "RealArm7dof-Energy0-v0")


def _project(scene: mujoco.MjvScene, points: np.ndarray, aspect: float) -> np.ndarray:
    """Normalised image coordinates in [-1, 1]² of points seen by the scene's GL camera, (K, 2)."""
    cam = scene.camera[0]
    pos, forward, up = np.array(cam.pos), np.array(cam.forward), np.array(cam.up)
    right = np.cross(forward, up)
    rel = points - pos
    depth = rel @ forward
    assert np.all(depth > cam.frustum_near), "a point lies behind the near plane"
    top, bottom = cam.frustum_top, cam.frustum_bottom
    half_width = cam.frustum_width if cam.frustum_width > 0 else 0.5 * (top - bottom) * aspect
    x = (rel @ right) / depth * cam.frustum_near - cam.frustum_center
    y = (rel @ up) / depth * cam.frustum_near
    return np.column_stack([x / half_width, (2 * y - top - bottom) / (top - bottom)])


@pytest.fixture(scope="module")
def envs():
    made = {env_id: make(env_id) for env_id in FAMILIES}
    for env in made.values():
        env.reset(seed=0)
    yield made
    for env in made.values():
        env.close()


@pytest.mark.parametrize("env_id", FAMILIES)
def test_every_view_frames_the_body(envs, env_id):
    base = envs[env_id].unwrapped
    width, height = 64, 48
    with Framer(base.model, view="side", body=base.task_info.body, width=width, height=height) as framer:
        for view in VIEWS:
            framer.reframe(base.data, view)
            image = framer.render(base.data)
            assert image.shape == (height, width, 3) and image.std() > 3.0
            uv = _project(framer.scene, bounding_points(base.model, base.data), width / height)
            assert np.all(np.abs(uv) <= 1.0), f"{env_id} {view}: points outside the frame, max {np.abs(uv).max()}"
            assert np.abs(uv).max() > 0.5, f"{env_id} {view}: the body is framed too small"
            if not framer.context:  # the runners bring their own floor
                assert np.any(base.model.geom_type == int(mujoco.mjtGeom.mjGEOM_PLANE))
            else:  # the arms: floor (and wall) drawn into the scene only
                assert framer.scene.ngeom > base.model.ngeom


def test_the_ant_is_inside_the_picture():
    """Segmentation: the long-legged ant (whose legs ran off the old frame) touches no image border."""
    env = make("AntRun-Energy0-v0")
    env.reset(seed=0)
    base = env.unwrapped
    with Framer(base.model, view="side", body="long_ant", width=64, height=64) as framer:
        for view in ("three-quarter", "top"):
            framer.reframe(base.data, view)
            mask = framer.body_mask(base.data)
            border = np.concatenate([mask[0], mask[-1], mask[:, 0], mask[:, -1]])
            assert mask.sum() > 50 and not border.any(), view
    env.close()


def test_tracking_follows_the_runner_and_fixed_views_stay():
    env = make("HalfCheetah-Energy0-v0")
    env.reset(seed=0)
    base = env.unwrapped
    assert travels(base.model) and not travels(make("VA-Energy0-v0").unwrapped.model)
    tracking = Framer(base.model, view="tracking", body="half_cheetah", width=32, height=32)
    side = Framer(base.model, view="side", body="half_cheetah", width=32, height=32)
    before = (tracking.reframe(base.data).camera(base.data).lookat.copy(),
              side.reframe(base.data).camera(base.data).lookat.copy())
    base.data.qpos[0] += 5.0  # rootx: five metres on
    mujoco.mj_forward(base.model, base.data)
    np.testing.assert_allclose(tracking.framing.camera(base.data).lookat - before[0], [5.0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(side.framing.camera(base.data).lookat, before[1])
    tracking.render(base.data)
    uv = _project(tracking.scene, bounding_points(base.model, base.data), 1.0)
    assert np.all(np.abs(uv) <= 1.0)
    tracking.close()
    side.close()
    env.close()


def test_unknown_camera_is_a_clear_error():
    with pytest.raises(MotorsynergyError, match=r"unknown camera 'tripod'.*side, three-quarter, top, tracking"):
        check_view("tripod")
    with pytest.raises(MotorsynergyError, match="did you mean 'top'"):
        check_view("tpo")


def test_images_are_written_in_the_format_of_their_suffix(tmp_path):
    import imageio.v3 as iio

    image = np.random.default_rng(0).integers(0, 255, (12, 16, 3), dtype=np.uint8)
    jpg = write_image(tmp_path / "a.jpg", image)
    assert jpg.read_bytes()[:3] == b"\xff\xd8\xff" and iio.imread(jpg).shape == (12, 16, 3)
    png = write_image(tmp_path / "a.png", image)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    np.testing.assert_array_equal(iio.imread(png), image)  # lossless
    with pytest.raises(MotorsynergyError, match=r"suffix '\.pgm2'"):
        write_image(tmp_path / "a.pgm2", image)


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_a_video_is_written_and_read_back(tmp_path, suffix):
    import imageio.v3 as iio

    frames = [np.full((48, 64, 3), 40 * k, np.uint8) for k in range(5)]
    with VideoWriter(tmp_path / f"clip{suffix}", fps=20) as video:
        for frame in frames:
            video.append(frame)
    back = iio.imread(tmp_path / f"clip{suffix}", index=None, **({"plugin": "FFMPEG"} if suffix == ".mp4" else {}))
    assert back.shape == (5, 48, 64, 3)
    np.testing.assert_allclose(back.reshape(5, -1).mean(axis=1), [40 * k for k in range(5)], atol=3)
    assert [p.name for p in tmp_path.iterdir()] == [f"clip{suffix}"]  # no temporary file left


def test_bad_video_outputs_are_clear_errors(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(MotorsynergyError, match="cannot write into"):
        check_video_path(tmp_path / "file" / "v.mp4", width=32, height=32)
    with pytest.raises(MotorsynergyError, match=r"suffix '\.avi'"):
        check_video_path(tmp_path / "v.avi", width=32, height=32)
    with pytest.raises(MotorsynergyError, match="even width and height"):
        check_video_path(tmp_path / "v.mp4", width=33, height=32)
    with pytest.raises(MotorsynergyError, match="no frames"):
        VideoWriter(tmp_path / "empty.gif", fps=10).close()
    assert not list(tmp_path.glob("*.gif")) and not list(tmp_path.glob(".*"))


def test_headless_child_errors_come_back_unchanged(tmp_path):
    """Bad input in the child is raised here as it was; it is not mistaken for a missing backend."""
    from motorsynergy.tasks.render import render_still_headless

    with pytest.raises(MotorsynergyError, match="unknown camera 'fisheye'") as info:
        render_still_headless("VA-Energy0-v0", tmp_path / "a.png", width=16, height=16, camera="fisheye")
    assert "every backend" not in str(info.value)


def test_no_backend_says_what_failed(tmp_path, monkeypatch):
    import motorsynergy.tasks.render as render

    monkeypatch.setattr(render, "BACKENDS", ("nogl",))
    monkeypatch.setenv("MUJOCO_GL", "nogl")
    with pytest.raises(MotorsynergyError, match=r"failed with every backend \(nogl: .*\).*libosmesa6"):
        render.render_still_headless("VA-Energy0-v0", tmp_path / "a.png", width=16, height=16)


def test_an_arm_is_framed_by_its_reach_not_its_pose():
    """A bent arm gets the same framing as a straight one: the sphere it can reach."""
    env = make("VA-Energy0-v0")
    env.reset(seed=0)
    base = env.unwrapped
    with Framer(base.model, view="side", body="vertical_arm", width=32, height=32) as framer:
        straight = framer.reframe(base.data)
        base.data.qpos[:] = [-1.5, -1.5]  # shoulder forward, elbow bent
        mujoco.mj_forward(base.model, base.data)
        bent = framer.reframe(base.data)
    assert bent.distance == pytest.approx(straight.distance, rel=0.02)  # the reset pose is not exactly qpos0
    np.testing.assert_allclose(bent.lookat, straight.lookat, atol=0.01)
    reach = 0.22 + 0.01  # two segments of 0.11 m and the fingertip's radius (docs/bodies.md)
    assert straight.radius == pytest.approx(reach, rel=0.1)
    env.close()
