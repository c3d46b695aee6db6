"""Fingerprints of the learner after a few hundred updates, to tell whether a change of the code moves its numbers.

A chaotic training run turns a one-ulp change of one update into another learning curve, so "the numbers are
unchanged" has to be checked bit for bit, at the shapes that matter: the bodies, widths and batch sizes of the
shipped plans' scales. For each case this trains one seed for ``--steps`` updates after the warm-up (no
evaluation) and hashes the learner state, every update's metrics and every exploration action. Run it on
two versions of the code and compare::

    XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \\
        PYTHONPATH=/path/to/old/src python scripts/learner_fingerprint.py --out old.json
    XLA_FLAGS=... python scripts/learner_fingerprint.py --out new.json --compare old.json

``--compare`` exits 1 and names the cases whose hashes differ. ``--learner-state flat`` fingerprints the
flat learner state (docs/training.md, "Speed notes"), whose numbers are its own: compare it with flat runs.
The hashes depend on the machine (XLA's CPU kernels differ between instruction sets), so compare two runs
on the same machine.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
import time

import jax
import numpy as np

#: (env id, algorithm, hidden width, batch size): the bodies and learner shapes of the shipped plans' scales
#: (smoke 8x8 / 32, quick and the arm and quadruped plans 64x64 / 128, Paper 1 decisive 256x256 / 256).
CASES: tuple[tuple[str, str, int, int], ...] = (
    ("HalfCheetah-Energy0-v0", "sac", 8, 32),
    ("HalfCheetah-Energy0-v0", "sac", 64, 128),
    ("HalfCheetah-Energy0-v0", "td3", 64, 128),
    ("HalfCheetahHeavy-Energy0-v0", "sac", 64, 128),
    ("FullCheetah-Energy0-v0", "sac", 64, 128),
    ("FullCheetahHeavy-Energy0-v4", "sac", 64, 128),
    ("FullCheetahHeavy-SymlossG-v6", "sac", 64, 128),
    ("VA-Energy0-v0", "sac", 64, 128),
    ("VA4dof-Energy0-v0", "sac", 64, 128),
    ("VA8dof-Energy0-v0", "sac", 64, 128),
    ("RealArm3dof-Energy0-v0", "sac", 64, 128),
    ("HalfCheetah-Energy0-v0", "sac", 256, 256),
    ("HalfCheetah-Energy0-v0", "td3", 256, 256),
    ("FullCheetah-Energy0-v0", "sac", 256, 256),
)


def fingerprint(env_id: str, algo: str, width: int, batch: int, steps: int,
                learner_state: str = "leaves") -> dict[str, str | float]:
    """Hashes of one seed's learner after ``steps`` updates (state, metrics, actions), and the seconds taken."""
    from motorsynergy.rl import SACConfig, TD3Config, TrainConfig, Trainer

    algo_config = (SACConfig if algo == "sac" else TD3Config)(hidden=(width, width))
    trainer = Trainer(TrainConfig(env_id=env_id, algo=algo, algo_config=algo_config, epochs=1, epoch_length=steps,
                                  warmup_steps=2 * batch, batch_size=batch, eval_episodes=0, seeds=(1,),
                                  checkpoint_every=1, learner_state=learner_state, results=tempfile.mkdtemp()))
    trainer.collector.warmup(trainer.warmup_steps)
    actions: list[np.ndarray] = []
    learn = trainer.seed_batch.learn

    def recording_learn(batch_rows, obs):  # every action the learner hands the env
        metrics, action = learn(batch_rows, obs)
        actions.append(np.asarray(action))
        return metrics, action

    trainer.seed_batch.learn = recording_learn
    started = time.perf_counter()
    _, metrics = trainer.collector.learn(steps, trainer.seed_batch)
    seconds = time.perf_counter() - started
    stacked = trainer.seed_batch.stack_metrics(metrics, trainer.metric_names)
    state = jax.tree.leaves(trainer.states()[0])
    return {
        "state": _digest(np.asarray(x) for x in state),
        "metrics": _digest(stacked[name] for name in sorted(stacked)),
        "actions": _digest(actions),
        "seconds_with_compile": round(seconds, 3),
    }


def _digest(arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=300, help="updates after the warm-up (default 300)")
    parser.add_argument("--out", required=True, help="JSON file to write")
    parser.add_argument("--compare", help="an earlier --out file: exit 1 if any case differs from it")
    parser.add_argument("--only", nargs="*", help="env ids to run (default: every case)")
    parser.add_argument("--learner-state", choices=("leaves", "flat"), default="leaves",
                        help="TrainConfig.learner_state (docs/training.md, 'Speed notes'); compare like with like")
    args = parser.parse_args(argv)
    out = {"steps": args.steps, "learner_state": args.learner_state, "cases": {}}
    for env_id, algo, width, batch in CASES:
        if args.only and env_id not in args.only:
            continue
        key = f"{env_id} {algo} {width}x{width} batch {batch}"
        out["cases"][key] = fingerprint(env_id, algo, width, batch, args.steps, args.learner_state)
        print(key, out["cases"][key], flush=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    if not args.compare:
        return 0
    with open(args.compare) as f:
        before = json.load(f)
    if before["steps"] != args.steps or before.get("learner_state", "leaves") != args.learner_state:
        then = before.get("learner_state", "leaves")
        print(f"cannot compare: {args.compare} has {before['steps']} steps with the {then} learner state, "
              f"this run {args.steps} with the {args.learner_state}")
        return 2
    differ = []
    for key, now in out["cases"].items():
        then = before["cases"].get(key)
        if then is None:
            print(f"{key}: not in {args.compare}")
            continue
        changed = [part for part in ("state", "metrics", "actions") if then[part] != now[part]]
        print(f"{key}: {'differs in ' + ', '.join(changed) if changed else 'identical'}"
              f"  ({then['seconds_with_compile']:.2f} s -> {now['seconds_with_compile']:.2f} s with the compile)")
        if changed:
            differ.append(key)
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
