"""The learner state as one flat buffer per dtype instead of one buffer per leaf: its speed, and its numbers.

The learning call takes and returns the whole learner state (74 arrays for SAC, donated). At 64x64 passing
them in and out costs about 200 µs of a 1-1.4 ms call (docs/benchmarks.md, section 10). Packing the state
into one flat buffer per dtype (float32, int32, uint32) removes most of that, but earlier measurements found
that XLA then fuses the update differently and the numbers move by one ulp. This benchmark asks whether
``jax.lax.optimization_barrier`` around the unpacked state (after the slices, before the concatenation) keeps
XLA from fusing across the packing, and so keeps the numbers of the leaf-per-buffer call bit for bit.

In one process on one core (``taskset``, XLA single-threaded), HalfCheetah-Energy0-v0, for each learner shape:

* ``leaves``: the call as it is (:func:`motorsynergy.rl.common.loop.learner_functions`' ``step_one``, donated);
* ``packed``: the same function with the state unpacked from flat buffers at the start and packed at the end
  (:class:`motorsynergy.rl.common.flatstate.FlatLayout`, what ``--learner-state flat`` trains with);
* ``packed+barrier``: the same with an optimization barrier on the unpacked and on the updated state.

Each variant runs ``--steps`` chained updates from the same state on the same batches (host sample included,
no env step), in ``--rounds`` rounds whose order rotates. Reported: µs per update (median over rounds, wall and
CPU), the per-round ratio to ``leaves`` (median), whether one update and the whole chain give the same
learner state as ``leaves`` bit for bit (and how many leaves differ after one update, the largest difference),
and how many optimization barriers are left in the compiled program.

Then the training loop itself (env step, buffer sample, learning call), as ``motorsynergy train`` runs it with
``--learner-state leaves`` and ``flat`` (:mod:`motorsynergy.rl.common.flatstate`): one Trainer of each in the
same process, ``--loop-steps`` env steps per round after the warm-up and the compile, ``--rounds`` rounds in
alternating order; env-steps/s of each (median), the per-round ratio flat / leaves (median) and CPU time.

    XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \\
        taskset -c 1 .venv/bin/python benchmarks/bench_packed_state.py --out benchmarks/out/packed_state.json
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from motorsynergy.rl import SACConfig, TD3Config, TrainConfig, Trainer
from motorsynergy.rl.common.flatstate import FlatLayout
from motorsynergy.rl.common.loop import learner_functions

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = ("leaves", "packed", "packed+barrier")


def packed_step(step_one: Callable, layout: FlatLayout, barrier: bool) -> Callable:
    """``step_one`` on a state held as flat buffers (optionally behind optimization barriers), donated."""
    fence = jax.lax.optimization_barrier if barrier else (lambda tree: tree)

    def step(flats, rows, obs):
        state, metrics, action = step_one(fence(layout.unpack(flats)), rows, obs)
        return layout.pack(fence(state)), metrics, action

    return jax.jit(step, donate_argnums=0)


def same_leaves(a: Any, b: Any) -> tuple[int, float]:
    """(number of leaves that differ bit for bit, largest absolute difference among them)."""
    pairs = [(np.asarray(x), np.asarray(y)) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True)]
    differ = [(x, y) for x, y in pairs if not np.array_equal(x, y)]
    largest = max((float(np.max(np.abs(x.astype(np.float64) - y.astype(np.float64)))) for x, y in differ),
                  default=0.0)
    return len(differ), largest


def measure(algo: str, width: int, batch: int, steps: int, rounds: int) -> dict[str, Any]:
    config = (SACConfig if algo == "sac" else TD3Config)(hidden=(width, width))
    trainer = Trainer(TrainConfig(env_id="HalfCheetah-Energy0-v0", algo=algo, algo_config=config, epochs=1,
                                  epoch_length=steps, warmup_steps=2000, batch_size=batch, eval_episodes=0,
                                  checkpoint_every=1, results=tempfile.mkdtemp()))
    trainer.collector.warmup(2000)
    fns = learner_functions(trainer.algorithm, trainer.algo_config, trainer.spec.obs_dim, trainer.spec.act_dim)
    state0 = jax.device_get(trainer.seed_batch.state[0])
    layout = FlatLayout(state0)
    calls = {"leaves": jax.jit(fns["step_one"], donate_argnums=0),
             "packed": packed_step(fns["step_one"], layout, barrier=False),
             "packed+barrier": packed_step(fns["step_one"], layout, barrier=True)}
    to_flat, from_flat = jax.jit(layout.pack), jax.jit(layout.unpack)
    obs = np.random.default_rng(1).normal(size=(steps, trainer.spec.obs_dim)).astype(np.float32)

    def run(name: str, n: int, seed: int) -> tuple[float, float, Any]:
        state = jax.tree.map(lambda x: jnp.array(x, copy=True), state0)
        held = state if name == "leaves" else to_flat(state)
        rngs = [np.random.default_rng(seed)]
        wall, cpu = time.perf_counter(), time.process_time()
        for t in range(n):
            held, _, action = calls[name](held, trainer.buffer.sample(rngs, batch)[0], obs[t])
            np.asarray(action)  # the env needs it
        jax.block_until_ready(held)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        return wall / n * 1e6, cpu / n * 1e6, jax.device_get(held if name == "leaves" else from_flat(held))

    row: dict[str, Any] = {"algo": algo, "hidden": width, "batch": batch, "steps": steps, "rounds": rounds,
                           "state_leaves": len(layout.slots), "flat_buffers": len(layout.dtypes)}
    one = {name: run(name, 1, 0)[2] for name in VARIANTS}  # also the compile
    chain = {name: run(name, steps, 7)[2] for name in VARIANTS}
    for name in VARIANTS[1:]:
        row[f"{name}_one_update_leaves_differing"], row[f"{name}_one_update_largest_diff"] = same_leaves(
            one["leaves"], one[name])
        row[f"{name}_chain_identical"] = same_leaves(chain["leaves"], chain[name])[0] == 0
    flats = to_flat(jax.tree.map(jnp.asarray, state0))
    compiled = calls["packed+barrier"].lower(flats, np.zeros((batch, trainer.buffer.width), np.float32),
                                             obs[0]).compile().as_text()
    row["barriers_in_compiled_program"] = compiled.count("opt-barrier")
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in VARIANTS}
    for r in range(rounds):
        for name in VARIANTS[r % 3:] + VARIANTS[:r % 3]:  # rotate the order: a drift within a round spreads
            wall, cpu, _ = run(name, steps, 100 + r)
            times[name].append((wall, cpu))
    for name, values in times.items():
        row[f"{name}_us_median"] = statistics.median(v[0] for v in values)
        row[f"{name}_cpu_us_median"] = statistics.median(v[1] for v in values)
        if name != "leaves":
            row[f"{name}_over_leaves_paired_median"] = statistics.median(
                v[0] / base[0] for v, base in zip(values, times["leaves"], strict=True))
    return row


def loop_rates(algo: str, width: int, batch: int, steps: int, rounds: int) -> dict[str, Any]:
    """Env-steps/s of the training loop with each learner layout, rounds alternating (see the docstring)."""
    config = (SACConfig if algo == "sac" else TD3Config)(hidden=(width, width))
    trainers = {layout: Trainer(TrainConfig(env_id="HalfCheetah-Energy0-v0", algo=algo, algo_config=config,
                                            epochs=1, epoch_length=steps, warmup_steps=2000, batch_size=batch,
                                            eval_episodes=0, learner_state=layout, results=tempfile.mkdtemp()))
                for layout in ("leaves", "flat")}
    for trainer in trainers.values():
        trainer.collector.warmup(2000)
        trainer.collector.learn(100, trainer.seed_batch)  # the compile
    rates: dict[str, list[tuple[float, float]]] = {layout: [] for layout in trainers}
    for r in range(rounds):
        for layout in (("leaves", "flat") if r % 2 == 0 else ("flat", "leaves")):
            trainer = trainers[layout]
            wall, cpu = time.perf_counter(), time.process_time()
            trainer.collector.learn(steps, trainer.seed_batch)
            rates[layout].append((steps / (time.perf_counter() - wall), time.process_time() - cpu))
    row: dict[str, Any] = {"algo": algo, "hidden": width, "batch": batch, "loop_steps": steps, "rounds": rounds}
    for layout, values in rates.items():
        row[f"{layout}_env_steps_per_s_median"] = statistics.median(v[0] for v in values)
        row[f"{layout}_cpu_s_total"] = sum(v[1] for v in values)
    row["flat_over_leaves_paired_median"] = statistics.median(
        f[0] / b[0] for f, b in zip(rates["flat"], rates["leaves"], strict=True))
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=9)
    parser.add_argument("--loop-steps", type=int, default=2000)
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "packed_state.json"))
    args = parser.parse_args()
    started, cpu = time.perf_counter(), time.process_time()
    rows = []
    for algo, width, batch in (("sac", 64, 128), ("td3", 64, 128), ("sac", 256, 256)):
        steps = args.steps if width <= 64 else max(args.steps // 4, 50)
        rows.append(measure(algo, width, batch, steps, args.rounds))
        print(json.dumps(rows[-1]), flush=True)
    loops = []
    for algo, width, batch in (("sac", 64, 128), ("td3", 64, 128)):
        loops.append(loop_rates(algo, width, batch, args.loop_steps, args.rounds))
        print(json.dumps(loops[-1]), flush=True)
    out = {"rows": rows, "loops": loops, "machine": platform.processor() or platform.machine(),
           "jax": jax.__version__, "date": time.strftime("%Y-%m-%d"), "wall_s": time.perf_counter() - started,
           "cpu_s": time.process_time() - cpu}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=2))
    print(f"benchmark: {out['wall_s']:.0f} s wall, {out['cpu_s']:.0f} s CPU")


if __name__ == "__main__":
    main()
