"""Pieces of the pipeline that need no training: progress and time left, manifests, checkpoint selection."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from motorsynergy import MotorsynergyError
from motorsynergy.experiments import Progress, select_checkpoints
from motorsynergy.experiments.manifest import Manifest, checkpoint_signature, fingerprint
from motorsynergy.experiments.progress import format_seconds


def test_time_left_is_the_mean_time_of_done_items_times_items_left():
    events = []
    out = io.StringIO()
    tracker = Progress(out, events.append).stage("collect", "env/sac/seed-1", 5)
    tracker.skip("checkpoint 1")  # skipped items cost nothing and do not enter the mean
    tracker.done_item("checkpoint 2", 2.0)
    tracker.done_item("checkpoint 3", 4.0)
    assert events[-1].eta == pytest.approx(3.0 * 2)  # mean 3 s, 2 items left
    assert "checkpoint 3 (3/5)  4.0 s  ~6.0 s left" in out.getvalue()
    assert "checkpoint 1" not in out.getvalue()  # work already done is not listed unless verbose


def test_format_seconds():
    assert [format_seconds(s) for s in (4.25, 42, 185, 3720)] == ["4.2 s", "42 s", "3 min 05 s", "1 h 02 min"]


def test_manifest_detects_missing_changed_and_stale_outputs(tmp_path):
    out = tmp_path / "x.npz"
    manifest = Manifest(tmp_path)
    assert manifest.is_current("rollouts", "1", out, "a") == "missing"
    out.write_bytes(b"complete")
    assert manifest.is_current("rollouts", "1", out, "a") == "no record of how it was made"
    manifest.record("rollouts", "1", out, "a")
    assert Manifest(tmp_path).is_current("rollouts", "1", out, "a") is None  # read back from pipeline.json
    assert Manifest(tmp_path).is_current("rollouts", "1", out, "b").startswith("stale")
    out.write_bytes(b"compl")
    assert Manifest(tmp_path).is_current("rollouts", "1", out, "a").startswith("truncated or corrupt")
    (tmp_path / "pipeline.json").write_text("{not json")  # a corrupt manifest records nothing
    assert Manifest(tmp_path).is_current("rollouts", "1", out, "a") == "no record of how it was made"


def test_fingerprints_follow_content(tmp_path):
    assert fingerprint({"a": 1, "b": 2}) == fingerprint({"b": 2, "a": 1}) != fingerprint({"a": 1, "b": 3})
    ckpt = tmp_path / "000001"
    ckpt.mkdir()
    (ckpt / "policy.npz").write_bytes(b"weights")
    first = checkpoint_signature(ckpt)
    (ckpt / "policy.npz").write_bytes(b"weightz")
    assert checkpoint_signature(ckpt) != first


def test_checkpoint_selection():
    checkpoints = [(e, Path(f"{e:06d}")) for e in (5, 10, 15, 20, 21)]
    assert [e for e, _ in select_checkpoints(checkpoints, every=5)] == [5, 10, 15, 20]
    assert [e for e, _ in select_checkpoints(checkpoints, epochs=[21, 5])] == [5, 21]
    with pytest.raises(MotorsynergyError, match=r"no complete checkpoint for epochs \[7\]"):
        select_checkpoints(checkpoints, epochs=[7])
    with pytest.raises(MotorsynergyError, match="every must be >= 1"):
        select_checkpoints(checkpoints, every=0)
