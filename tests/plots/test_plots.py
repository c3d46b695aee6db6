"""Figures on small synthetic experiments: the matplotlib objects (axes, labels, series, plotted values).

Values are checked against independent computations from the tables on disk (synergy.csv and the
summarize stage's process_all_surface.csv), not against the figure code's own helpers.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from motorsynergy.cli import main
from motorsynergy.errors import MotorsynergyError
from motorsynergy.plots import KINDS, draw, figure_notes, groups_from, read_group_file, save_figure
from motorsynergy.report.synthetic import make_synthetic_experiment

SEEDS = (1, 2)
CHECKPOINTS = 3
EVERY = 2
ENVS = (
    ("VA4dof-Energy0-v0", "sac", 1.0, "VA4dof"),
    ("VA4dof-Energy0-v0", "td3", 0.6, "VA4dof"),
    ("VA6dof-Energy0-v0", "sac", 0.8, "VA6dof"),
)


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    root = tmp_path_factory.mktemp("plots") / "exp"
    return make_synthetic_experiment(root, seeds=SEEDS, checkpoints=CHECKPOINTS, every=EVERY, envs=ENVS)


@pytest.fixture(scope="module")
def groups(experiment):
    return groups_from([experiment])


def _synergy(run_path):
    with open(run_path / "synergy.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))[::-1]  # training order
    return {k: np.array([float(r[k]) for r in rows]) for k in ("Surface Area", "P", "PI", "E")}


def _runs(experiment, env, algo):
    return [experiment / env / algo / f"seed-{s}" for s in SEEDS]


def _main_axes(fig):
    return [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]


def test_groups_default_to_one_per_env_id_and_split_by_algorithm(groups):
    assert [g.label for g in groups] == ["VA4dof-Energy0-v0", "VA6dof-Energy0-v0"]
    assert [len(g.runs) for g in groups] == [4, 2]


def test_every_kind_draws_and_a_figure_saves_as_png_and_svg(groups, tmp_path):
    for kind in KINDS:
        target = groups[0].runs[0] if kind.takes == "run" else groups
        fig = draw(kind, target)
        assert fig.axes and any(ax.get_xlabel() or ax.get_ylabel() for ax in fig.axes), kind.name
    paths = save_figure(fig, tmp_path / "reconstruction.png")  # the last kind
    assert [p.suffix for p in paths] == [".png", ".svg"]
    assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in paths[1].read_bytes()[:500]


def test_learning_curves_plot_the_seed_mean_of_synergy_csv_against_env_steps(experiment, groups):
    fig = draw("learning-curves", groups)
    axes = _main_axes(fig)
    assert [ax.get_ylabel().split()[0] for ax in axes] == [
        "spatiotemporal",
        "performance",
        "performance-energy",
        "P×PI",
    ]
    assert all(ax.get_xlabel() == "environment steps" for ax in axes)
    sa_axis = axes[0]
    labels = [line.get_label() for line in sa_axis.get_lines()]
    assert labels == [
        "VA4dof-Energy0-v0 (SAC) (2 seeds)",
        "VA4dof-Energy0-v0 (TD3) (2 seeds)",
        "VA6dof-Energy0-v0 (SAC) (2 seeds)",
    ]
    expected = np.mean(
        [_synergy(r)["Surface Area"] for r in _runs(experiment, "VA4dof-Energy0-v0", "td3")], axis=0
    )
    line = sa_axis.get_lines()[1]
    np.testing.assert_allclose(line.get_ydata(), expected, rtol=1e-12)
    # x in env steps: epochs 2, 4, 6 at the synthetic 1000 steps per epoch (from progress.csv)
    np.testing.assert_array_equal(line.get_xdata(), [2000.0, 4000.0, 6000.0])
    assert len(sa_axis.collections) == 3  # one ± std band per series
    legend = [t.get_text() for t in fig.legends[0].get_texts()]  # one legend below the panels
    assert legend == labels


def test_development_has_three_y_axes_per_series(groups):
    fig = draw("development", groups)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert titles == ["VA4dof-Energy0-v0 (SAC)", "VA4dof-Energy0-v0 (TD3)", "VA6dof-Energy0-v0 (SAC)"]
    assert len(fig.axes) == 9  # each panel: SA axis + P twin + PI twin
    ylabels = sorted(ax.get_ylabel() for ax in fig.axes[:1] + fig.axes[3:5])
    assert any("performance P" in y for y in [ax.get_ylabel() for ax in fig.axes])
    assert ylabels


def test_development_third_axis_clears_the_second_axis_ticks_and_label(groups, tmp_path):
    """The PI spine stands right of the P axis's tick labels and label: on several panels, and on one narrow
    panel whose P ticks are wide (the demo's, -1200 to -200, ran into the spine at a fixed offset)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    wide = make_synthetic_experiment(tmp_path / "wide", seeds=SEEDS, checkpoints=CHECKPOINTS, every=EVERY,
                                     envs=ENVS[:1])
    for table in wide.rglob("synergy.csv"):
        with open(table, newline="") as handle:
            rows = list(csv.DictReader(handle))
        for i, row in enumerate(rows[::-1]):  # training order; the demo's ranges: P ticks -1400 ... -200
            f = i / (len(rows) - 1)
            row.update({"P": str(-1190.0 + 990.0 * f), "PI": str(-50.0 - 470.0 * f),
                        "Surface Area": str(5.5 + 2.5 * f)})
        with open(table, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    for some in (groups_from([wide]), groups):
        fig = draw("development", some)
        renderer = FigureCanvasAgg(fig).get_renderer()
        fig.draw(renderer)  # the layout of a saved figure
        n = len(fig.axes) // 3
        twins = fig.axes[n:]  # per panel: the P twin, then the PI twin
        for right, third in zip(twins[0::2], twins[1::2], strict=True):
            assert right.yaxis.get_tightbbox(renderer).x1 <= third.spines["right"].get_window_extent(renderer).x0


def test_stopping_curves_follow_the_prefix_definitions(experiment, groups):
    fig = draw("stopping", groups)
    axes = _main_axes(fig)
    assert [ax.get_ylabel() for ax in axes] == ["FSA", "DSA", "ASA"]
    sa = np.array([_synergy(r)["Surface Area"] for r in _runs(experiment, "VA4dof-Energy0-v0", "sac")])
    asa = np.array([[s[: c + 1].max() - s[: c + 1].min() for c in range(CHECKPOINTS)] for s in sa])
    dsa = sa - sa[:, :1]
    np.testing.assert_allclose(axes[2].get_lines()[0].get_ydata(), asa.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(axes[1].get_lines()[0].get_ydata(), dsa.mean(axis=0), rtol=1e-12, atol=1e-15)
    assert axes[2].get_lines()[0].get_ydata()[0] == 0.0


def test_bars_match_the_summarize_stage(experiment, groups):
    fig = draw("synergy-bars", groups)
    axes = _main_axes(fig)
    assert [ax.get_ylabel() for ax in axes] == ["final area FSA", "development DSA", "range ASA"]
    # wrapped after a hyphen, level under the bars (rotated labels overlapped their neighbours)
    assert [t.get_text() for t in axes[0].get_xticklabels()] == ["VA4dof-\nEnergy0-v0", "VA6dof-\nEnergy0-v0"]
    bars = axes[0].patches
    assert len(bars) == 3  # 2 groups x 2 algorithms, but VA6dof has no TD3 runs: no bar (not a zero bar)
    assert [t.get_text() for t in axes[0].texts] == ["n/a"]
    assert fig.legends and [t.get_text() for t in fig.legends[0].get_texts()] == ["SAC", "TD3"]
    with open(experiment / "summary" / "VA4dof-Energy0-v0" / "final_summary.csv", newline="") as handle:
        rows = {r["Algorithms"]: r for r in csv.DictReader(handle)}
    sac_va4, _, td3_va4 = bars  # order: SAC bars for each group, then TD3 bars
    assert sac_va4.get_height() == pytest.approx(float(rows["SAC"]["FSA mean"]), rel=1e-12)
    assert td3_va4.get_height() == pytest.approx(float(rows["TD3"]["FSA mean"]), rel=1e-12)
    assert any("no finite value" in n and "n/a" in n for n in figure_notes(fig))
    perf = _main_axes(draw("performance-bars", groups))
    assert [ax.get_ylabel() for ax in perf] == ["final performance FP (return)", "final FPI = FP/FE (return/rad)",
                                                  "final energy FE (rad)"]
    assert perf[2].patches[0].get_height() == pytest.approx(float(rows["SAC"]["FE mean"]), rel=1e-12)


def test_asa_vs_p_and_swapped(groups):
    fig = draw("asa-vs-p", groups)
    axes = _main_axes(fig)
    assert [ax.get_ylabel() for ax in axes] == ["range ASA"] * 3
    assert [ax.get_xlabel() for ax in axes] == ["final performance FP (return)", "final FPI = FP/FE (return/rad)",
                                                  "final energy FE (rad)"]
    assert len(axes[0].containers) == 2  # one errorbar series per algorithm
    x_sac = axes[0].get_lines()[0].get_xdata()
    swapped = _main_axes(draw("p-vs-asa", groups))
    assert swapped[0].get_ylabel() == "final performance FP (return)" and swapped[0].get_xlabel() == "range ASA"
    np.testing.assert_allclose(swapped[0].get_lines()[0].get_ydata(), x_sac)
    assert all(c.has_xerr and c.has_yerr for c in axes[0].containers)  # spread on both axes
    # long group names: the points are numbered, the key is the figure's title
    assert [t.get_text() for t in axes[0].texts][:2] == ["1", "2"]
    assert fig._suptitle.get_text() == "1 = VA4dof-Energy0-v0   2 = VA6dof-Energy0-v0"


def test_energy_and_returns_read_progress_csv(groups):
    fig = draw("energy", groups)
    axes = _main_axes(fig)
    labels = ["performance P (return)", "energy E (rad)", "PI = P/E (return/rad)"]
    assert [ax.get_ylabel() for ax in axes] == labels
    assert all(len(ax.get_lines()) == 3 for ax in axes)
    assert len(axes[1].get_lines()[0].get_xdata()) == CHECKPOINTS * EVERY  # every epoch of progress.csv
    assert "progress.csv" in figure_notes(fig)[0]
    from_rollouts = _main_axes(draw("energy", groups, source="synergy"))
    assert len(from_rollouts[1].get_lines()[0].get_xdata()) == CHECKPOINTS
    returns = _main_axes(draw("returns", groups))
    assert [ax.get_ylabel() for ax in returns] == ["training return", "evaluation return"]


def test_energy_from_progress_adds_the_speed_offset_and_refuses_runs_without_a_recorded_target(tmp_path):
    """P = summed ori_reward + L v* for a speed task (docs/synergy.md); a run.json without target_speed (an
    older run) cannot give P from progress.csv, so the figure draws the checkpoints' P instead and says why."""
    import json

    from motorsynergy.plots import groups_from
    from motorsynergy.plots.development import _progress_pe
    from motorsynergy.report.synthetic import make_synthetic_experiment
    from motorsynergy.synergy.tables import read_csv

    root = make_synthetic_experiment(tmp_path / "exp", seeds=(1,))
    run = groups_from([str(root)])[0].runs[0]
    meta = json.loads((run.path / "run.json").read_text())
    rows = read_csv(run.path / "progress.csv")
    ori = np.array([float(r["eval/ori_return_mean"]) for r in rows])
    assert np.array_equal(_progress_pe(run)[1], ori)  # no target speed: P is the sum
    with open(run.path / "progress.csv", encoding="utf-8") as handle:
        text = handle.read()
    lines = text.splitlines()
    lines = [lines[0] + ",eval/length_mean"] + [line + ",1000.0" for line in lines[1:]]
    (run.path / "progress.csv").write_text("\n".join(lines) + "\n")
    (run.path / "run.json").write_text(json.dumps(meta | {"target_speed": 3.0}))
    speed_run = groups_from([str(root)])[0].runs[0]
    np.testing.assert_array_equal(_progress_pe(speed_run)[1], ori + 3000.0)
    (run.path / "run.json").write_text(json.dumps({k: v for k, v in meta.items() if k != "target_speed"}))
    older = groups_from([str(root)])
    assert _progress_pe(older[0].runs[0]) is None
    fig = draw("energy", older)
    assert any("older version" in note for note in figure_notes(fig))


def test_r2_curves_one_line_per_checkpoint_with_a_colour_bar(groups):
    run = groups[0].runs[0]
    fig = draw("r2-curves", run)
    main = _main_axes(fig)
    assert [ax.get_title() for ax in main] == ["spatiotemporal synergies", "spatial synergies"]
    assert [len(ax.get_lines()) for ax in main] == [CHECKPOINTS, CHECKPOINTS]
    assert len(main[0].get_lines()[0].get_xdata()) == 9 and len(main[1].get_lines()[0].get_xdata()) == 4
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert len(bars) == 1 and bars[0].get_ylabel() == "environment steps"
    # first and last checkpoints get the two ends of the colour map
    first, last = main[0].get_lines()[0].get_color(), main[0].get_lines()[-1].get_color()
    assert first != last


def test_r2_curves_without_data_say_so_in_the_panel(groups, tmp_path):
    import shutil

    from motorsynergy.plots.data import Run

    source = groups[0].runs[0].path
    shutil.copytree(source, tmp_path / "seed-1")
    path = tmp_path / "seed-1" / "synergy_long.csv"
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    for row in rows:
        if row["metric"].startswith("spatial/"):
            row["value"] = "nan"  # every spatial R² undefined (constant joints)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    main = _main_axes(draw("r2-curves", Run.load(tmp_path / "seed-1")))
    assert not main[1].get_lines() and "no data" in main[1].texts[0].get_text()
    assert main[0].get_lines() and not main[0].texts


def test_component_figures_have_one_panel_per_joint_or_synergy(groups):
    run4, run6 = groups[0].runs[0], groups[1].runs[0]
    spatial = draw("spatial-components", run4)
    assert len(spatial.axes) == 3 and all(len(ax.patches) == 4 for ax in spatial.axes)
    assert [t.get_text() for t in spatial.axes[0].get_yticklabels()] == [f"joint {d}" for d in range(1, 5)]
    named = draw("spatial-components", run4, joint_names=["a", "b", "c", "d"])
    assert [t.get_text() for t in named.axes[0].get_yticklabels()] == ["a", "b", "c", "d"]
    st = draw("spatiotemporal-components", run6)
    assert len(st.axes) == 6 * 3
    assert [len(ax.get_lines()) for ax in st.axes] == [2] * 18  # the waveform and the zero line
    assert len(st.axes[0].get_lines()[0].get_xdata()) == 400  # the VA window [300, 700)
    act = draw("activations", run4)
    assert len(act.axes) == 2 and len(act.axes[0].patches) == 10 * 3 and len(act.axes[1].get_lines()) == 3
    rec = draw("reconstruction", run6)
    assert len(rec.axes) == 6 and all(len(ax.get_lines()) == 2 for ax in rec.axes)


def test_a_missing_column_names_it_and_the_command(tmp_path):
    root = make_synthetic_experiment(tmp_path / "bad", seeds=(1,), checkpoints=2, envs=ENVS[:1])
    run = root / "VA4dof-Energy0-v0" / "sac" / "seed-1"
    text = (run / "synergy.csv").read_text().replace("Surface Area", "Surface")
    (run / "synergy.csv").write_text(text)
    with pytest.raises(MotorsynergyError, match=r"synergy.csv: missing columns \['Surface Area'\].*analyze"):
        draw("learning-curves", groups_from([root]))
    progress = (run / "progress.csv").read_text().replace("train/return", "train/ret")
    (run / "progress.csv").write_text(progress)
    with pytest.raises(MotorsynergyError, match=r"progress.csv: missing columns \['train/return'\].*train"):
        draw("returns", groups_from([root]))


def test_groups_from_labels_and_group_files(experiment, tmp_path):
    va4 = experiment / "VA4dof-Energy0-v0"
    groups = groups_from([f"four={va4}", f"six={experiment / 'VA6dof-Energy0-v0' / 'sac'}"])
    assert [(g.label, len(g.runs)) for g in groups] == [("four", 4), ("six", 2)]
    toml = tmp_path / "g.toml"
    toml.write_text(f'[groups]\n"6 dof" = ["{experiment / "VA6dof-Energy0-v0"}"]\n"4 dof" = ["{va4 / "sac"}"]\n')
    assert [label for label, _ in read_group_file(toml)] == ["6 dof", "4 dof"]
    assert [(g.label, len(g.runs)) for g in groups_from([toml])] == [("6 dof", 2), ("4 dof", 2)]
    js = tmp_path / "g.json"
    js.write_text(json.dumps({"groups": {"all": [str(experiment)]}}))
    assert [(g.label, len(g.runs)) for g in groups_from([js])] == [("all", 6)]
    with pytest.raises(MotorsynergyError, match="no runs"):
        groups_from([tmp_path])


def test_plot_cli(experiment, tmp_path, capsys):
    assert main(["plot", "--list"]) == 0
    assert len(capsys.readouterr().out.strip().splitlines()) == len(KINDS) + 1  # and `synergies` (a file)
    out = tmp_path / "lc.svg"
    assert main(["plot", "learning-curves", str(experiment), "-o", str(out)]) == 0
    assert out.is_file() and out.with_suffix(".png").is_file()
    assert b"<svg" in out.read_bytes()[:600]
    assert main(["plot", "learnign-curves", str(experiment)]) == 2
    assert "did you mean learning-curves" in capsys.readouterr().err
    assert main(["plot", "r2-curves", str(experiment), "-o", str(tmp_path / "r2.png")]) == 2
    assert "draws one run" in capsys.readouterr().err
    run = experiment / "VA4dof-Energy0-v0" / "sac" / "seed-1"
    assert (
        main(["plot", "reconstruction", str(run), "--epoch", "4", "-o", str(tmp_path / "rec.png"), "--png-only"])
        == 0
    )
    assert (tmp_path / "rec.png").is_file() and not (tmp_path / "rec.svg").exists()


def test_plot_list_does_not_import_matplotlib():
    import subprocess
    import sys

    code = (
        "import sys; from motorsynergy.cli import main; main(['plot', '--list']); "
        "print('matplotlib' in sys.modules, 'numpy' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1].startswith("False")


def test_similarity_over_training_draws_the_similarity_table_mean_over_seeds(experiment, groups, tmp_path):
    fig = draw("similarity", groups)
    over, pairs = fig.axes
    assert over.get_xlabel() == "environment steps" and over.get_ylabel() == "similarity to final synergies"
    assert pairs.get_ylabel() == "seed-to-seed similarity"
    solid = [line for line in over.get_lines() if line.get_linestyle() == "-"]
    dashed = [line for line in over.get_lines() if line.get_linestyle() == "--" and len(line.get_xdata())]
    assert len(solid) == len(dashed) == 3  # one line and one shuffled baseline per (env, algorithm) series
    assert all("shuffled baseline" in line.get_label() for line in dashed)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert len(legend) == 4 and legend[-1].startswith("shuffled baseline")  # the series, then one baseline entry
    assert len(pairs.patches) == 3 and len(pairs.get_xticklabels()) == 3  # one bar per series (2 seeds each)
    # independent: the `similarity` command's table for the two SAC seeds of the 4-joint arm
    out = tmp_path / "similarity.csv"
    assert main(["similarity", *map(str, _runs(experiment, "VA4dof-Energy0-v0", "sac")), "--shuffles", "100",
                 "-o", str(out)]) == 0
    with open(out, newline="") as handle:
        rows = list(csv.DictReader(handle))
    to_final = [r for r in rows if r["comparison"] == "to-final"]
    expected = [np.mean([float(r["similarity"]) for r in to_final if int(r["epoch_a"]) == e])
                for e in (2, 4, 6)]
    line = next(line for line in solid if line.get_label().startswith("VA4dof-Energy0-v0 (SAC)"))
    assert np.asarray(line.get_xdata()).tolist() == [2000.0, 4000.0, 6000.0]
    np.testing.assert_allclose(line.get_ydata(), expected, rtol=1e-9)
    assert line.get_ydata()[-1] == pytest.approx(1.0)
    base = next(d for d in dashed if d.get_label().startswith("_VA4dof-Energy0-v0 (SAC)"))
    np.testing.assert_allclose(
        base.get_ydata(),
        [np.mean([float(r["baseline_mean"]) for r in to_final if int(r["epoch_a"]) == e]) for e in (2, 4, 6)],
    )
    (across,) = [r for r in rows if r["comparison"] == "across-runs"]
    assert pairs.patches[0].get_height() == pytest.approx(float(across["similarity"]))


def test_similarity_names_runs_without_rollouts(tmp_path, capsys):
    root = make_synthetic_experiment(tmp_path / "few", seeds=(1,), checkpoints=2, envs=ENVS[:1], analyze=False)
    run = root / "VA4dof-Energy0-v0" / "sac" / "seed-1"
    fig = draw("similarity", groups_from([root]))
    assert len(fig.axes) == 1  # one seed: no seed-to-seed panel
    assert any("one seed" in note for note in figure_notes(fig))
    for path in (run / "rollouts").iterdir():
        path.unlink()
    with pytest.raises(MotorsynergyError, match="rollout files"):
        draw("similarity", groups_from([root]))
    assert main(["plot", "similarity", str(root), "-o", str(tmp_path / "s.png")]) == 2
    assert "motorsynergy collect" in capsys.readouterr().err


def test_components_are_drawn_with_positive_activations_and_no_variance_marked():
    from motorsynergy.plots.components import oriented_factors
    from motorsynergy.synergy.analysis import analyze_array

    rng = np.random.default_rng(2)
    wave = np.sin(np.linspace(0, 6, 40))[:, None] * np.array([1.0, -0.5, 0.3])  # (steps, joints)
    amplitude = -(1.0 + rng.uniform(size=(6, 1, 1)))  # every episode a negative multiple: rank 1
    dec = analyze_array(amplitude * wave[None], "spatiotemporal")
    w, c, share = oriented_factors(dec, 3)
    assert c[:, 0].mean() > 0  # positive activations
    np.testing.assert_allclose(c[:, :1] @ w[:1].reshape(1, -1),
                               dec.activations[:, :1] @ dec.synergies[:1].reshape(1, -1), atol=1e-12)
    assert share[0] == pytest.approx(1.0) and (share[1:] < 1e-9).all()  # the rest: no variance


def test_a_missing_evaluation_is_explained_from_run_json_not_guessed():
    from types import SimpleNamespace

    from motorsynergy.plots.development import _no_eval_reason

    chose = [SimpleNamespace(meta={"config": {"eval_episodes": 0}})] * 2
    assert "were trained without evaluation episodes (eval_episodes = 0" in _no_eval_reason(chose)
    assert "--eval-episodes 0?" not in _no_eval_reason(chose)  # the demo chose it: no hint to the user
    mixed = [*chose[:1], SimpleNamespace(meta={"config": {"eval_episodes": 3}})]
    assert _no_eval_reason(mixed).startswith("1 of 2 runs")
    assert _no_eval_reason([SimpleNamespace(meta={"target_speed": None})]) == ("progress.csv has no evaluation "
                                                                           "values for every run.")
    assert "older version" in _no_eval_reason([SimpleNamespace(meta={})])
