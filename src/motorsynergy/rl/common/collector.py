"""The collector: steps every seed's env, feeds the replay buffer, and calls the learner once per step.

The host side of training (envs and buffer are numpy, the learner is jitted). Per env step, with the
default ``updates_per_call = 1``: step each seed's env with its current action, insert the transitions,
sample one batch per seed, then one learner call ``learn(batch, obs)`` that updates and returns the next
exploration action (drawn with the *updated* policy), so an env step costs one dispatch.

With ``updates_per_call = K > 1`` (a declared deviation from the papers' algorithm, recorded in run.json):
K env steps are taken with the same policy (K - 1 cheap action calls), then K batches are sampled and the
K updates run in one scanned call. Each update then sees the buffer as it is after the K steps, and the
policy lags the updates by up to K - 1 steps; this is how Brax and PureJaxRL amortise the per-call cost,
and its effect on learning is measured in docs/benchmarks.md before any scale uses it.

Episodes: every reset is seeded from ``(seed, stream, episode counter)``, and a training episode ends at
the env's own end or at the end of the call (the warm-up, the epoch), so checkpoints fall where no episode
is in flight.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium
import numpy as np

from motorsynergy.rl.common.buffer import ReplayBuffer
from motorsynergy.rl.common.envs import EnvShape, reset_seed, to_env_action
from motorsynergy.rl.common.hoststate import HostState
from motorsynergy.rl.common.seeds import SeedBatch

__all__ = ["TRAIN_STREAM", "Collector"]

#: ``first_action(obs) -> actions`` of the first step of a call.
StartFn = Callable[[np.ndarray], np.ndarray]
#: ``next_action(obs, last) -> actions`` after each step (``None`` allowed after the last).
NextFn = Callable[[np.ndarray, bool], "np.ndarray | None"]

#: Reset-seed stream of the training episodes (evaluation: ``evaluate.EVAL_STREAM``).
TRAIN_STREAM = 0


class Collector:
    """The training envs of N seeds, stepped in lock-step into one :class:`ReplayBuffer`.

    Parameters
    ----------
    envs : one env per seed
    spec : their dimensions and action bounds
    buffer : the replay buffer the transitions go to
    host : counters and per-seed generators (``env_steps``, ``train_steps`` and ``episodes`` advance here)
    batch_size : transitions per update
    updates_per_call : K, the updates of one learner call (see the module docstring)
    """

    def __init__(self, envs: Sequence[gymnasium.Env], spec: EnvShape, buffer: ReplayBuffer, host: HostState,
                 batch_size: int, updates_per_call: int = 1) -> None:
        self.envs = list(envs)
        self.spec = spec
        self.buffer = buffer
        self.host = host
        self.batch_size = int(batch_size)
        self.updates_per_call = int(updates_per_call)

    def _reset(self, k: int) -> np.ndarray:
        host = self.host
        obs, _ = self.envs[k].reset(seed=reset_seed(host.seeds[k], TRAIN_STREAM, int(host.episodes[k])))
        host.episodes[k] += 1
        return np.asarray(obs, np.float32)

    def _episodes(self, n_steps: int, first_action: StartFn, next_action: NextFn) -> list[list[float]]:
        """Run ``n_steps`` env steps per seed: ``first_action(obs)`` gives the first step's actions,
        ``next_action(obs, last)`` is called after every step (the last included) with the next
        observations and gives the next actions. Returns the returns of the episodes that ended, per seed."""
        n = len(self.envs)
        spec = self.spec
        obs = np.stack([self._reset(k) for k in range(n)])
        returns: list[list[float]] = [[] for _ in range(n)]
        running = np.zeros(n)
        action = first_action(obs) if n_steps else None
        for t in range(n_steps):
            next_obs = np.empty_like(obs)
            reward = np.empty(n, np.float32)
            terminal = np.empty(n, np.float32)
            ended = []
            for k, env in enumerate(self.envs):
                o, r, term, trunc, _ = env.step(to_env_action(action[k], spec))
                next_obs[k], reward[k], terminal[k] = o, r, float(term)
                running[k] += r
                if term or trunc:
                    ended.append(k)
            self.buffer.add(obs, action, reward, next_obs, terminal)
            last = t == n_steps - 1
            for k in range(n) if last else ended:
                returns[k].append(float(running[k]))
                running[k] = 0.0
            obs = next_obs
            if not last:
                for k in ended:
                    obs[k] = self._reset(k)
            self.host.env_steps += 1
            action = next_action(obs, last)
        return returns

    def warmup(self, n_steps: int) -> list[list[float]]:
        """``n_steps`` env steps per seed with uniform random actions in [-1, 1] (no learning)."""
        def uniform(obs: np.ndarray, last: bool = False) -> np.ndarray | None:
            if last:
                return None
            draws = [rng.uniform(-1.0, 1.0, self.spec.act_dim) for rng in self.host.rngs]
            return np.stack(draws).astype(np.float32)
        return self._episodes(n_steps, uniform, uniform)

    def learn(self, n_steps: int, learner: SeedBatch) -> tuple[list[list[float]], list[Any]]:
        """``n_steps`` env steps per seed, each followed by one update (``updates_per_call`` per call).

        Returns the ended episodes' returns per seed and the learner calls' metrics (device arrays; one
        entry per step for K = 1, one K-long entry per call otherwise, see :meth:`SeedBatch.stack_metrics`).
        A K that does not divide ``n_steps`` leaves a shorter last call.
        """
        metrics: list[Any] = []
        k_calls = self.updates_per_call
        host, buffer, size = self.host, self.buffer, self.batch_size
        taken = 0  # env steps since the last learner call (K > 1)

        def one_update(obs: np.ndarray, last: bool) -> np.ndarray:
            step_metrics, action = learner.learn(buffer.sample(host.rngs, size), obs)
            metrics.append(step_metrics)
            host.train_steps += 1
            return action

        def k_updates(obs: np.ndarray, last: bool) -> np.ndarray:
            nonlocal taken
            taken += 1
            if taken < k_calls and not last:
                return learner.act(obs)
            call_metrics, action = learner.learn_many(buffer.sample_stacked(host.rngs, size, taken), obs)
            metrics.append(call_metrics)
            host.train_steps += taken
            taken = 0
            return action

        returns = self._episodes(n_steps, learner.act, one_update if k_calls == 1 else k_updates)
        return returns, metrics
