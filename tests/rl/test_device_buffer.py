"""The replay buffer on the device gives the learner the same batches as the host buffer, hence the same
training, and checkpoints the same arrays (docs/algorithms.md, 'Where the replay buffer lives')."""

from __future__ import annotations

import numpy as np
import pytest

from motorsynergy.rl.common.buffer import ReplayBuffer
from motorsynergy.rl.common.device_buffer import DeviceReplayBuffer, make_buffer, wants_device_buffer


def _fill(buffer, n_steps, rng):
    for _ in range(n_steps):
        n = buffer.n_seeds
        buffer.add(rng.normal(size=(n, 3)).astype(np.float32), rng.uniform(-1, 1, (n, 2)).astype(np.float32),
                   rng.normal(size=n).astype(np.float32), rng.normal(size=(n, 3)).astype(np.float32),
                   (rng.uniform(size=n) < 0.1).astype(np.float32))


def test_the_device_ring_holds_and_samples_what_the_host_ring_does_through_a_wrap():
    host, device = ReplayBuffer(2, 7, 3, 2), DeviceReplayBuffer(2, 7, 3, 2)
    _fill(host, 11, np.random.default_rng(0))  # 11 inserts into 7 slots: the ring wraps
    _fill(device, 11, np.random.default_rng(0))
    assert (host.pointer, host.size) == (device.pointer, device.size) == (4, 7)
    np.testing.assert_array_equal(np.asarray(device.data), host.data)
    a = [np.random.default_rng(5), np.random.default_rng(6)]
    b = [np.random.default_rng(5), np.random.default_rng(6)]
    x, y = host.sample(a, 16), device.sample(b, 16)
    assert x.shape == (2, 16, host.width) == y.shape
    np.testing.assert_array_equal(x, np.asarray(y))
    x, y = host.sample_stacked(a, 4, 3), device.sample_stacked(b, 4, 3)
    assert x.shape == (2, 3, 4, host.width) == y.shape
    np.testing.assert_array_equal(x, np.asarray(y))
    for name, value in host.state_arrays().items():
        np.testing.assert_array_equal(value, device.state_arrays()[name])
    restored = DeviceReplayBuffer(2, 7, 3, 2)
    restored.load_state_arrays(host.state_arrays(), where="test")
    np.testing.assert_array_equal(np.asarray(restored.data), host.data)
    from motorsynergy.errors import MotorsynergyError

    with pytest.raises(MotorsynergyError, match="capacity"):
        DeviceReplayBuffer(2, 3, 3, 2).load_state_arrays(host.state_arrays(), where="test")


def test_auto_keeps_the_host_buffer_on_a_cpu():
    import jax

    assert wants_device_buffer("device") and not wants_device_buffer("host")
    assert wants_device_buffer("auto") == (jax.default_backend() != "cpu")
    assert type(make_buffer("host", 1, 4, 3, 2)) is ReplayBuffer
    assert type(make_buffer("device", 1, 4, 3, 2)) is DeviceReplayBuffer


@pytest.mark.parametrize("updates_per_call", [1, 4])
def test_training_with_the_device_buffer_gives_the_host_buffers_numbers(tmp_path, updates_per_call):
    from motorsynergy.rl import SACConfig, TrainConfig, train
    from motorsynergy.synergy.tables import read_csv

    def run(where):
        config = TrainConfig(env_id="Pendulum-v1", algo_config=SACConfig(hidden=(16, 16)), epochs=2,
                             epoch_length=150, batch_size=32, buffer_size=500, warmup_steps=100, eval_episodes=1,
                             checkpoint_every=1, updates_per_call=updates_per_call, buffer_device=where,
                             save_buffer=True, results=str(tmp_path / where), experiment="e")
        folder = train(config)[0]
        return folder, read_csv(folder / "progress.csv")

    (host_run, host_rows), (device_run, device_rows) = run("host"), run("device")
    keys = [k for k in host_rows[0] if k.startswith(("train/", "eval/")) and k != "train/sps"]
    assert keys and all(h[k] == d[k] for h, d in zip(host_rows, device_rows, strict=True) for k in keys)
    a = np.load(host_run / "checkpoints" / "000002" / "buffer.npz")
    b = np.load(device_run / "checkpoints" / "000002" / "buffer.npz")
    assert sorted(a.files) == sorted(b.files) and all(np.array_equal(a[f], b[f]) for f in a.files)
