"""Stable-Baselines3 side of the RL benchmarks; runs in benchmarks/.venv-sb3 (never a project dependency).

Create that venv once (``torch==2.13.0`` takes the CPU wheel where the machine has one; plain ``torch``
would pull a multi-GB CUDA build)::

    python3 -m venv benchmarks/.venv-sb3
    benchmarks/.venv-sb3/bin/pip install torch==2.13.0 stable-baselines3==2.9.2 \\
        "gymnasium[mujoco]==1.4.0" mujoco==4.0.1

Then:

    benchmarks/.venv-sb3/bin/python benchmarks/sb3_worker.py speed --algo sac --steps 3000
    benchmarks/.venv-sb3/bin/python benchmarks/sb3_worker.py learn --seed 1 --steps 100000 --out FILE.csv

Hyper-parameters are the reference's (= motorsynergy's defaults): 256x256 nets, batch 256, buffer 1e6,
tau 5e-3, gamma 0.99, one gradient step per env step; SAC lr 3e-4, alpha auto with initial 1.0 and
target entropy -|A|, 1000 warm-up steps; TD3 lr 1e-3, policy delay 2, target noise 0.2 clip 0.5,
exploration sigma 0.1, 10000 warm-up steps.
"""

from __future__ import annotations

import argparse
import csv
import json
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import SAC, TD3
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.noise import NormalActionNoise


def make_model(algo: str, env: gym.Env, seed: int, learning_starts: int | None = None):
    common = dict(policy_kwargs=dict(net_arch=[256, 256]), batch_size=256, buffer_size=1_000_000, tau=5e-3,
                  gamma=0.99, train_freq=1, gradient_steps=1, seed=seed, device="cpu", verbose=0)
    if algo == "sac":
        return SAC("MlpPolicy", env, learning_rate=3e-4, ent_coef="auto_1.0", target_entropy="auto",
                   learning_starts=1000 if learning_starts is None else learning_starts, **common)
    act_dim = env.action_space.shape[0]
    return TD3("MlpPolicy", env, learning_rate=1e-3, policy_delay=2, target_policy_noise=0.2,
               target_noise_clip=0.5, action_noise=NormalActionNoise(np.zeros(act_dim), 0.1 * np.ones(act_dim)),
               learning_starts=10_000 if learning_starts is None else learning_starts, **common)


class Timer(BaseCallback):
    def __init__(self, start: int) -> None:
        super().__init__()
        self.start, self.t0 = start, None

    def _on_step(self) -> bool:
        if self.num_timesteps == self.start:
            self.t0 = time.perf_counter()
        return True


def evaluate(model, seed: int, episodes: int = 3) -> float:
    env = gym.make("HalfCheetah-v5")
    total = []
    for i in range(episodes):
        obs, _ = env.reset(seed=10_000 * seed + i)
        done, ret = False, 0.0
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, r, term, trunc, _ = env.step(action)
            ret += r
            done = term or trunc
        total.append(ret)
    return float(np.mean(total))


class EvalEvery(BaseCallback):
    def __init__(self, every: int, seed: int, out: str) -> None:
        super().__init__()
        self.every, self.seed, self.out, self.t0 = every, seed, out, time.perf_counter()
        with open(out, "w", newline="") as f:
            csv.writer(f).writerow(["env_steps", "eval_return_mean", "wall_time_s"])

    def _on_step(self) -> bool:
        if self.num_timesteps % self.every == 0:
            ret = evaluate(self.model, self.seed)
            with open(self.out, "a", newline="") as f:
                csv.writer(f).writerow([self.num_timesteps, ret, time.perf_counter() - self.t0])
        return True


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("mode", choices=("speed", "learn"))
    p.add_argument("--algo", default="sac", choices=("sac", "td3"))
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="sb3_learn.csv")
    args = p.parse_args()
    torch.set_num_threads(1)
    env = gym.make("HalfCheetah-v5")
    if args.mode == "speed":
        warm = 1500  # 1000 warm-up + 500 training steps (compile/allocator warm-up), then time args.steps
        model = make_model(args.algo, env, args.seed, learning_starts=1000)
        timer = Timer(warm)
        model.learn(total_timesteps=warm + args.steps, callback=timer)
        print(json.dumps({"algo": args.algo, "steps_per_s": args.steps / (time.perf_counter() - timer.t0)}))
    else:
        model = make_model(args.algo, env, args.seed)
        model.learn(total_timesteps=args.steps, callback=EvalEvery(10_000, args.seed, args.out))


if __name__ == "__main__":
    main()
