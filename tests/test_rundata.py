"""The rollout-file schema shared by collection, legacy import and analysis."""

from __future__ import annotations

import numpy as np
import pytest

from motorsynergy import MotorsynergyError
from motorsynergy.rundata import Rollouts, episode_stats, load_rollouts, rollout_path, save_rollouts
from rollout_helpers import assert_same_rollout_arrays


def _rollouts(n=3, length=5, d=2):
    rng = np.random.default_rng(0)
    lengths = np.array([5, 4, 5][:n])
    info = {"ori_reward": rng.normal(size=(n, length)), "energy": rng.random((n, length))}
    return Rollouts(
        actions=rng.uniform(-1, 1, (n, length, d)),
        observations=rng.normal(size=(n, length, 4)),
        lengths=lengths,
        epoch=7,
        info=info,
        reset_seeds=np.arange(n),
    )


def test_round_trip(tmp_path):
    ro = _rollouts()
    ro.stats = episode_stats(ro.info, ro.lengths, pure_key=None)
    path = rollout_path(tmp_path, 7)
    assert path.name == "000007.npz"
    save_rollouts(path, ro)
    back = load_rollouts(path)
    np.testing.assert_array_equal(back.actions, ro.actions)
    np.testing.assert_array_equal(back.applied_actions, ro.actions)
    np.testing.assert_array_equal(back.info["energy"], ro.info["energy"])
    assert back.epoch == 7 and back.stats["energy_mean"] == ro.stats["energy_mean"]
    assert np.isnan(back.stats["pure_return_mean"])


def test_rollout_files_are_stored_and_deflated_ones_still_load(tmp_path):
    """Rollout files are written without deflate (float64 trajectories barely compress, and deflate was most
    of a checkpoint's write); a file written deflated, as earlier versions did, reads back the same."""
    import io
    import zipfile

    ro = _rollouts()
    path = save_rollouts(rollout_path(tmp_path, 7), ro)
    with zipfile.ZipFile(path) as archive:
        assert {info.compress_type for info in archive.infolist()} == {zipfile.ZIP_STORED}
    with np.load(path) as stored:
        arrays = {name: stored[name] for name in stored.files}
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    old = tmp_path / "old" / "000007.npz"
    old.parent.mkdir()
    old.write_bytes(buffer.getvalue())
    with zipfile.ZipFile(old) as archive:
        assert {info.compress_type for info in archive.infolist()} == {zipfile.ZIP_DEFLATED}
    assert_same_rollout_arrays(load_rollouts(path), load_rollouts(old), equal_nan=False)


def test_episode_stats_sums_each_episode_over_its_own_length():
    info = {"ori_reward": np.ones((2, 3)), "energy": np.array([[1.0, 2.0, 3.0], [1.0, 1.0, 99.0]])}
    stats = episode_stats(info, np.array([3, 2]), pure_key="ori_reward", speed_offset=0.5)
    assert stats["energy_mean"] == pytest.approx((6.0 + 2.0) / 2)
    assert stats["energy_std"] == pytest.approx(2.0)
    assert stats["ori_return_mean"] == pytest.approx(((3 + 1.5) + (2 + 1.0)) / 2)
    assert stats["pure_return_mean"] == stats["ori_return_mean"]


def test_bad_shapes_are_reported():
    with pytest.raises(MotorsynergyError, match=r"add an episode axis"):
        Rollouts(actions=np.zeros((5, 2)), observations=np.zeros((5, 2)), lengths=[5], epoch=0)
    with pytest.raises(MotorsynergyError, match="lengths must lie"):
        Rollouts(actions=np.zeros((1, 5, 2)), observations=np.zeros((1, 5, 3)), lengths=[6], epoch=0)


def test_truncated_file_is_reported(tmp_path):
    path = rollout_path(tmp_path, 1)
    save_rollouts(path, _rollouts())
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(MotorsynergyError, match="truncated or corrupt"):
        load_rollouts(path)
