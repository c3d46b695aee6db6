"""motorsynergy similarity RUN_OR_EXPERIMENT_OR_FILE...: does the same synergy emerge, and when?

Spatial synergies of every checkpoint's rollouts are compared with the run's final ones (cosine after
optimal matching, with a shuffled baseline), and the final synergies of every pair of runs (seeds, or
bodies with the same joint count) and synergy files with each other. One table, one command; formulas in
docs/synergy.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from motorsynergy.cli.synergy import parse_window  # the same START:LENGTH syntax

__all__ = ["DESCRIPTION", "HELP", "RAW_DESCRIPTION", "add_arguments", "handle"]

HELP = "synergy similarity between checkpoints, seeds and bodies (matched cosine vs shuffled baseline)"
DESCRIPTION = __doc__
#: Keep the description's line breaks in ``--help``.
RAW_DESCRIPTION = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "paths", nargs="+", metavar="PATH",
        help="run folders (run.json + rollouts/), experiment folders (every run inside), or .npz files "
        "written by `synergy --type spatial --save-synergies`",
    )
    parser.add_argument("--k", type=int, default=None,
                        help="synergies compared (default: the smallest k with VAF >= 90%% of the first input's "
                             "final checkpoint)")
    parser.add_argument("--method", choices=("pca", "nmf"), default="pca",
                        help="pca (default) or nmf of the sign-split actions (compared as signed vectors)")
    parser.add_argument("--window", type=parse_window, default=(0, None), metavar="START:LENGTH",
                        help="steps of each (end-aligned) episode to use (default: all)")
    parser.add_argument("--episodes", type=int, default=10, help="rollout episodes per checkpoint (default 10)")
    parser.add_argument("--threshold", type=float, default=0.9,
                        help="a run has settled once every later checkpoint is at least this similar to the "
                             "final one (default 0.9)")
    parser.add_argument("--shuffles", type=int, default=200, help="shuffles for the baseline (default 200)")
    parser.add_argument("-o", "--out", default="similarity.csv", help="output CSV (default ./similarity.csv)")


def _groups(args: argparse.Namespace) -> list:
    from motorsynergy.errors import MotorsynergyError
    from motorsynergy.synergy.analysis import find_runs
    from motorsynergy.synergy.compare import file_synergy_set, run_synergy_sets

    nmf_options = {"split": True} if args.method == "nmf" else None
    groups = []
    for text in args.paths:
        path = Path(text)
        if path.is_file() and path.suffix == ".npz":
            groups.append([file_synergy_set(path)])
            continue
        runs = [path] if (path / "run.json").is_file() or (path / "rollouts").is_dir() else find_runs(path)
        if not runs:
            raise MotorsynergyError("no runs in this folder", where=str(path),
                                    fix="pass a run folder, an experiment folder or a synergy .npz file")
        for run in runs:
            k = args.k if args.method == "nmf" else None  # PCA: every component, k chosen afterwards
            groups.append(run_synergy_sets(run, k, method=args.method, nmf_options=nmf_options,
                                           window=args.window, n_episodes=args.episodes))
    return groups


def handle(args: argparse.Namespace) -> int:
    from motorsynergy.synergy.compare import compare_synergy_sets, settled_epoch

    groups = _groups(args)
    rows, k = compare_synergy_sets(groups, args.k, n_shuffles=args.shuffles, out=args.out)
    methods = sorted({g[-1].method if g[-1].saved_k is not None else args.method for g in groups})
    print(f"spatial {' and '.join(methods)} synergies, k = {k}; similarity = mean matched |cos| "
          f"(shuffled baseline mean / 95th percentile)")
    for group in groups:
        saved = group[-1].saved_k
        if saved is not None and saved > k:
            print(f"note: {group[-1].label} holds {saved} synergies; only its first {k} are compared (--k {k})")
    for group in groups:
        mine = [r for r in rows if r["comparison"] == "to-final" and r["a"] == group[-1].label]
        if not mine:
            continue
        print(f"{group[-1].label}: each checkpoint vs its final (epoch {group[-1].epoch})")
        for r in mine:
            print(f"  epoch {r['epoch_a']:>7}  {r['similarity']:.3f}   "
                  f"({r['baseline_mean']:.3f} / {r['baseline_p95']:.3f})")
        epoch = settled_epoch([r["epoch_a"] for r in mine], [r["similarity"] for r in mine], args.threshold)
        print(f"  settled (>= {args.threshold:g} from then on) at epoch {epoch}")
    across = [r for r in rows if r["comparison"] == "across-runs"]
    if across:
        print("final synergies across runs:")
        for r in across:
            print(f"  {r['a']}  vs  {r['b']}: {r['similarity']:.3f}   "
                  f"({r['baseline_mean']:.3f} / {r['baseline_p95']:.3f})")
    joints = {g[-1].n_joints for g in groups}
    if len(joints) > 1:
        print(f"(pairs with different joint counts {sorted(joints)} are not compared)")
    print(f"wrote {args.out}")
    return 0
