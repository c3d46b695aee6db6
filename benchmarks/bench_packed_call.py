"""The learning call with a packed batch and one metric vector, against the five-array call it replaced.

In one process, on one core (run it under ``taskset -c N``, XLA single-threaded), for SAC and TD3 at the quick
scale's learner (64x64, batch 128) and the papers' (256x256, batch 256), HalfCheetah-Energy0-v0:

* ``five``: the call as it was: the host gathers a batch and copies it into five contiguous arrays
  (``obs, action, reward, next_obs, terminal``), the jitted update takes them and returns its metrics as a
  dict (one device buffer per metric);
* ``packed``: the call as it is (:func:`motorsynergy.rl.common.loop.learner_functions`): the gathered rows
  go in as one array and are split inside the jit, the metrics come out as one vector.

Both run the same ``--steps`` updates from the same state on the same batches (the host sample is part of
each step, the env step is not), in ``--rounds`` interleaved rounds; the epoch's metrics are stacked and read
at the end of each round, as the loop does; the order alternates from round to round. Reported: µs per step
(median and best round, wall and CPU), the median and quartiles of the per-round ratio packed / five (two runs
next to each other in time: robust to the machine's slow drifts), and whether the two ended in the same learner
state and metrics, bit for bit. Also the deterministic action of one
evaluation step, from the whole learner state (as before) and from the policy's parameters alone (as now).

    XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \\
        taskset -c 1 .venv/bin/python benchmarks/bench_packed_call.py --out benchmarks/out/packed_call.json
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from motorsynergy.rl import SACConfig, TD3Config, TrainConfig, Trainer
from motorsynergy.rl.common.buffer import Batch, unpack_batch
from motorsynergy.rl.common.loop import learner_functions

ROOT = Path(__file__).resolve().parents[1]


def five_arrays_step(update, explore):
    """The learning call as it was: five batch arrays in, a dict of metrics out."""

    def step(state, batch: Batch, obs):
        key, k_update, k_act = jax.random.split(state.key, 3)
        state, metrics = update(state.replace(key=key), batch, k_update)
        return state, metrics, explore(state, obs[None], k_act)[0]

    return jax.jit(step, donate_argnums=0)


def measure(algo: str, width: int, batch: int, steps: int, rounds: int) -> dict:
    config = (SACConfig if algo == "sac" else TD3Config)(hidden=(width, width))
    trainer = Trainer(TrainConfig(env_id="HalfCheetah-Energy0-v0", algo=algo, algo_config=config, epochs=1,
                                  epoch_length=steps, warmup_steps=2000, batch_size=batch, eval_episodes=0,
                                  checkpoint_every=1, results=tempfile.mkdtemp()))
    trainer.collector.warmup(2000)
    buffer, obs_dim, act_dim = trainer.buffer, trainer.spec.obs_dim, trainer.spec.act_dim
    fns = learner_functions(trainer.algorithm, trainer.algo_config, obs_dim, act_dim)
    variants = {
        "five": five_arrays_step(fns["update"], trainer.algorithm.make_explore(trainer.algo_config, act_dim)),
        "packed": jax.jit(fns["step_one"], donate_argnums=0),
    }
    stack_dicts = jax.jit(lambda steps: {name: jnp.stack([m[name] for m in steps]) for name in steps[0]})
    stack_vectors = jax.jit(jnp.stack)
    state0 = jax.device_get(trainer.seed_batch.state[0])
    obs = np.random.default_rng(1).normal(size=(steps, obs_dim)).astype(np.float32)

    def run(name: str, seed: int):
        state = jax.tree.map(lambda x: jnp.array(x, copy=True), state0)
        rngs = [np.random.default_rng(seed)]
        call, per_step = variants[name], []
        wall, cpu = time.perf_counter(), time.process_time()
        for t in range(steps):
            rows = buffer.sample(rngs, batch)[0]
            if name == "five":
                rows = Batch(*(np.ascontiguousarray(x) for x in unpack_batch(rows, obs_dim, act_dim)))
            state, metrics, action = call(state, rows, obs[t])
            np.asarray(action)  # the env needs it
            per_step.append(metrics)
        read = jax.device_get((stack_dicts if name == "five" else stack_vectors)(per_step))
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        if name == "five":
            read = np.stack([read[n] for n in sorted(read)], axis=1)
        return wall / steps * 1e6, cpu / steps * 1e6, jax.device_get(state), np.asarray(read)

    for name in variants:  # compile
        run(name, 0)
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in variants}
    identical = True
    ratios = []
    for r in range(rounds):
        ends = {}
        order = ("five", "packed") if r % 2 == 0 else ("packed", "five")  # ABBA: a drift within a round cancels
        for name in order:
            wall, cpu, state, metrics = run(name, 100 + r)
            times[name].append((wall, cpu))
            ends[name] = (state, metrics)
        ratios.append(times["packed"][-1][0] / times["five"][-1][0])
        (s1, m1), (s2, m2) = ends["five"], ends["packed"]
        identical &= np.array_equal(m1, m2) and all(
            np.array_equal(np.asarray(a), np.asarray(b)) for a, b in zip(jax.tree.leaves(s1), jax.tree.leaves(s2),
                                                                      strict=True))
    row = {"algo": algo, "hidden": width, "batch": batch, "steps": steps, "rounds": rounds,
           "identical": bool(identical)}
    for name, values in times.items():
        row[f"{name}_us_median"] = statistics.median(v[0] for v in values)
        row[f"{name}_us_best"] = min(v[0] for v in values)
        row[f"{name}_cpu_us_median"] = statistics.median(v[1] for v in values)
    row["packed_over_five_median"] = row["packed_us_median"] / row["five_us_median"]
    # the ratio of the two runs next to each other in time, per round: robust to the machine's slow drifts
    row["paired_ratio_median"] = statistics.median(ratios)
    row["paired_ratio_quartiles"] = statistics.quantiles(ratios, n=4)[::2] if len(ratios) > 1 else ratios * 2
    row.update(eval_costs(trainer, fns))
    return row


def eval_costs(trainer: Trainer, fns: dict) -> dict:
    """µs of one deterministic evaluation call for one observation: whole state in, or the policy's alone."""
    state = trainer.seed_batch.state[0]
    policy_apply, policy_of = fns["eval_one"], fns["policy_of"]
    whole = jax.jit(lambda state, obs: policy_apply(policy_of(state), obs))
    alone = jax.jit(policy_apply)
    obs = np.zeros((1, trainer.spec.obs_dim), np.float32)
    out = {}
    for name, call in (("eval_whole_state_us", lambda: whole(state, obs)),
                       ("eval_policy_params_us", lambda: alone(policy_of(state), obs))):
        np.asarray(call())
        best = np.inf
        for _ in range(3):
            started = time.perf_counter()
            for _ in range(500):
                np.asarray(call())
            best = min(best, (time.perf_counter() - started) / 500 * 1e6)
        out[name] = best
    out["eval_same_actions"] = bool(np.array_equal(np.asarray(whole(state, obs)),
                                                   np.asarray(alone(policy_of(state), obs))))
    return out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--rounds", type=int, default=15)
    p.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "packed_call.json"))
    args = p.parse_args()
    started, cpu = time.perf_counter(), time.process_time()
    rows = []
    for algo, width, batch in (("sac", 64, 128), ("td3", 64, 128), ("sac", 256, 256), ("td3", 256, 256)):
        steps = args.steps if width <= 64 else max(args.steps // 4, 50)
        rows.append(measure(algo, width, batch, steps, args.rounds))
        print(json.dumps(rows[-1]), flush=True)
    out = {"rows": rows, "machine": platform.processor() or platform.machine(), "jax": jax.__version__,
           "wall_s": time.perf_counter() - started, "cpu_s": time.process_time() - cpu}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
