"""``motorsynergy synergy FILE``: synergies of any recording (EMG, mocap, actions), no training.

Prints the VAF (or R²) curve, its area and the number of synergies by three criteria; writes the curve as
CSV and, with ``--save-synergies``, W, C and the reconstruction for one k. Methods and formulas:
``docs/synergy.md``.
"""

from __future__ import annotations

import argparse

from motorsynergy.cli._options import Options, build
from motorsynergy.errors import MotorsynergyError
from motorsynergy.synergy.options import CountThresholds, NMFOptions

__all__ = ["COUNT_OPTIONS", "DESCRIPTION", "HELP", "NMF_OPTIONS", "add_arguments", "handle"]

HELP = "synergies (PCA, NMF) of any (episodes, time, channels) recording"
DESCRIPTION = (
    "Spatial, spatiotemporal or temporal synergies of a .npy/.npz/.csv recording: prints the "
    "VAF (or R²) curve for k = 1..K, its area and the number of synergies (smallest k with VAF >= 90 %, "
    "the same with every channel >= 75 %, the knee), and writes the curve as CSV (one row per k, then "
    "a row 'area'). See docs/synergy.md."
)

#: The flags of :class:`NMFOptions` (``--split-signs``, ``--restarts``, ``--seed``, ``--tol``, ``--max-iter``).
NMF_OPTIONS = Options(NMFOptions, rename={"split": "split-signs"})
#: The flags of :class:`CountThresholds` (``--vaf-threshold``, ``--channel-threshold``).
COUNT_OPTIONS = Options(CountThresholds)


def parse_window(text: str) -> tuple[int, int | None]:
    """``"100:300"`` -> (100, 300); ``"100"`` (no length) -> (100, None): from step 100 to the end."""
    try:
        start, _, length = text.partition(":")
        return int(start), (int(length) if length else None)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--window must be START:LENGTH (integers), got {text!r}") from None


def _align(text: str) -> int | None:
    if text.lower() == "none":
        return None
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--align must be a joint index or 'none', got {text!r}") from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help=".npy (episodes, steps, channels), .npz, or .csv (rows = samples)")
    parser.add_argument("--type", required=True, choices=("spatial", "spatiotemporal", "temporal"), dest="kind")
    parser.add_argument(
        "--method",
        choices=("pca", "nmf"),
        default="pca",
        help="pca (default) or nmf: non-negative synergies of non-negative data such as EMG envelopes "
        "(spatial only; negative data is refused unless --split-signs)",
    )
    parser.add_argument(
        "--save-synergies",
        metavar="FILE.npz",
        default=None,
        help="write W (synergies), C (activations), the reconstruction, the decomposed data and its mean "
        "for --k synergies",
    )
    parser.add_argument(
        "--k", type=int, default=None, help="synergies to save (default: the VAF criterion's k, else all)"
    )
    parser.add_argument(
        "--window",
        type=parse_window,
        default=(0, None),
        metavar="START:LENGTH",
        help="analyse steps [START, START+LENGTH); START alone (--window 100) means from step START to the "
        "end of each episode (default: all steps)",
    )
    parser.add_argument(
        "--align",
        type=_align,
        default=None,
        metavar="JOINT|none",
        help="phase-align each episode to the argmax of this channel (spatiotemporal; default none)",
    )
    parser.add_argument(
        "--definition",
        choices=("reference", "vaf"),
        default="vaf",
        help="R²: 'vaf' = standard variance accounted for (default), 'reference' = the papers' numbers",
    )
    parser.add_argument("--key", default=None, help="array to use in an .npz holding several")
    parser.add_argument("-o", "--out", default=None, help="output CSV (default: FILE.<type>.<method>.synergy.csv)")
    NMF_OPTIONS.add_to(parser, "nmf (with --method nmf)")
    COUNT_OPTIONS.add_to(parser, "how many synergies")


def handle(args: argparse.Namespace) -> int:
    from motorsynergy.synergy.tool import synergy_of_file

    start, length = args.window
    if length is not None and length < 1:
        raise MotorsynergyError(
            f"window length must be >= 1, got {length}", where="--window", fix="use START:LENGTH"
        )
    if args.method != "pca" and args.kind != "spatial":
        raise MotorsynergyError(
            f"--method {args.method} needs --type spatial", where="--method", fix="use --type spatial"
        )
    given_nmf = NMF_OPTIONS.values(args)
    if given_nmf and args.method != "nmf":
        flags = ", ".join(f.names[-1] for f in NMF_OPTIONS.flags if f.path in given_nmf)
        raise MotorsynergyError(f"{flags} applies to --method nmf", where="command line",
                                fix="add --method nmf, or drop the nmf options")
    if args.k is not None and args.save_synergies is None:
        raise MotorsynergyError("--k chooses the synergies to save", where="--k",
                                fix="add --save-synergies FILE.npz")
    nmf = build(NMFOptions, given_nmf, where="command line")
    counts = build(CountThresholds, COUNT_OPTIONS.values(args), where="command line")
    nmf_options = nmf.as_kwargs() if args.method == "nmf" else None
    dec, out = synergy_of_file(
        args.file,
        args.kind,
        start=start,
        length=length,
        align_joint=args.align,
        definition=args.definition,
        out=args.out,
        key=args.key,
        method=args.method,
        nmf_options=nmf_options,
        save=args.save_synergies,
        save_k=args.k,
        vaf_threshold=counts.vaf_threshold,
    )
    n, t, d = dec.centred.shape
    window = f"steps {start}..{start + length - 1}" if length is not None else f"steps {start} to the end"
    print(f"{args.kind} {args.method} synergy of {args.file}: {n} episodes x {t} steps x {d} channels "
          f"({window}), R² = {args.definition}")
    for k, value in enumerate(dec.r2(args.definition), start=1):
        extra = ""
        if dec.fits is not None:
            fit = dec.fits[k - 1]
            state = "converged" if fit.converged else "NOT converged (raise --max-iter)"
            extra = f"  ({fit.n_iter} iterations, {state}; best of {fit.restarts} restarts)"
        print(f"  k={k:<3d} R²={value:.6f}{extra}")
    print(f"  area = {dec.area(args.definition):.6f}")
    if dec.fits is not None:
        print(f"  nmf: tol {nmf.tol:g}, max_iter {nmf.max_iter}, seed {nmf.seed}")
    count = dec.synergy_count(counts.vaf_threshold, counts.channel_threshold)
    print(f"  number of synergies: VAF >= {count.vaf_threshold:g}: {_k(count.vaf)}; every channel >= "
          f"{count.channel_threshold:g} too: {_k(count.channel_vaf)}; knee: {_k(count.knee)}")
    from motorsynergy.synergy.tool import area_path

    print(f"wrote {out} (R² by k) and {area_path(out)} (the areas)")
    if args.save_synergies is not None:
        k = args.k if args.k is not None else (count.vaf or dec.n_components)
        found = {v for v in (count.vaf, count.channel_vaf, count.knee) if v is not None}
        disagree = "; the criteria disagree, pass --k to choose" if len(found) > 1 else ""
        why = "chosen with --k" if args.k is not None else (
            f"the VAF criterion, the default{disagree}" if count.vaf is not None
            else "every computed synergy: VAF never reached the threshold")
        print(f"wrote {args.save_synergies} (k = {k}: {why})")
    return 0


def _k(value: int | None) -> str:
    return "not reached" if value is None else f"k = {value}"
