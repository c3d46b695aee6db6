"""Every command's configuration flags come from its config dataclass: a field added to the config is a flag,
with the field's docstring as help, and the parsed flags build the config (docs/architecture.md, 'Extending')."""

from __future__ import annotations

import dataclasses

import pytest

from motorsynergy.cli import build_parser
from motorsynergy.errors import MotorsynergyError


def _commands():
    from motorsynergy.cli import analyze, collect, play, plot, synergy

    return [("collect", collect.OPTIONS, ()), ("play", play.OPTIONS, ()),
            ("analyze", analyze.OPTIONS, ("agent",)), ("synergy", synergy.NMF_OPTIONS, ()),
            ("synergy", synergy.COUNT_OPTIONS, ()), ("plot", plot.OPTIONS, ())]


@pytest.mark.parametrize("command,options,skipped", _commands(), ids=lambda v: getattr(v, "__name__", None))
def test_every_field_of_the_commands_config_is_a_flag_with_its_docstring(command, options, skipped):
    from motorsynergy.cli._options import field_docs

    fields = {f.name for f in dataclasses.fields(options.root)} - set(skipped)
    assert {f.path for f in options.flags} == fields
    docs = field_docs(options.root)
    parser = build_parser(command)
    sub = next(a for a in parser._subparsers._group_actions[0].choices.values() if a.prog.endswith(command))
    helps = {tuple(a.option_strings): a.help for a in sub._actions}
    for flag in options.flags:
        text = next(h for names, h in helps.items() if set(flag.names) <= set(names))
        assert docs.get(flag.path, "")[:20].replace("%", "%%") in text


def test_parsed_flags_build_the_config():
    from motorsynergy.cli import analyze, collect, play
    from motorsynergy.cli._options import build

    args = build_parser("collect").parse_args(["collect", "R", "--n-steps", "300", "--seed", "5"])
    assert build(collect.OPTIONS.root, collect.OPTIONS.values(args), where="t").as_dict() == {
        "n_episodes": 10, "n_steps": 300, "seed": 5}
    args = build_parser("play").parse_args(["play", "R", "--checkpoint", "3", "--width", "64"])
    config = build(play.OPTIONS.root, play.OPTIONS.values(args), where="t")
    assert (config.epoch, config.width, config.height) == (3, 64, 480)
    args = build_parser("analyze").parse_args(["analyze", "R", "--start", "250", "--checkpoints", "1", "1", "9",
                                               "--align-joint", "none"])
    assert analyze.OPTIONS.values(args) == {"start": 250, "checkpoints": (1, 1, 9), "align_joint": None}


def test_analyze_overrides_reach_the_settings(tmp_path):
    """``--length`` alone switches to the fixed window; a generated flag overrides the agent's row."""
    import numpy as np

    from motorsynergy.cli import main
    from motorsynergy.fileio import atomic_write_json
    from motorsynergy.rundata import Rollouts, rollout_path, save_rollouts

    run = tmp_path / "exp" / "HalfCheetah-Energy0-v0" / "sac" / "seed-1"
    atomic_write_json(run / "run.json", {"env_id": "HalfCheetah-Energy0-v0", "algo": "sac", "seed": 1,
                                         "analysis_agent": "HC", "status": "imported"})
    rng = np.random.default_rng(0)
    for epoch in (1, 2):
        save_rollouts(rollout_path(run, epoch), Rollouts(rng.uniform(-1, 1, (3, 400, 6)), np.zeros((3, 400, 17)),
                                                         np.full(3, 400), epoch,
                                                         stats={"ori_return_mean": -1.0, "energy_mean": 1.0}))
    assert main(["analyze", str(run), "--length", "100", "--start", "50", "--n-episodes", "3",
                 "--n-components", "2"]) == 0
    long = (run / "synergy_long.csv").read_text()
    assert ",window/start,,50.0" in long and ",window/length,,100.0" in long


def test_plot_passes_a_kind_only_the_options_its_function_takes(tmp_path, capsys):
    from motorsynergy.cli import main
    from motorsynergy.plots.kinds import kind_options

    assert kind_options("r2-curves") == ("definition",)
    assert "performance" in kind_options("development") and "epoch" in kind_options("activations")
    assert main(["plot", "stopping", str(tmp_path), "--pure"]) == 2
    assert "stopping takes no --pure" in capsys.readouterr().err


def test_a_synergy_tool_nmf_option_without_nmf_is_refused(tmp_path, capsys):
    import numpy as np

    from motorsynergy.cli import main

    np.save(tmp_path / "x.npy", np.abs(np.random.default_rng(0).standard_normal((2, 30, 3))))
    assert main(["synergy", str(tmp_path / "x.npy"), "--type", "spatial", "--restarts", "3"]) == 2
    assert "--restarts applies to --method nmf" in capsys.readouterr().err
    with pytest.raises(MotorsynergyError, match="vaf_threshold"):
        from motorsynergy.synergy.options import CountThresholds

        CountThresholds(vaf_threshold=1.5)


def test_lr_sets_the_configs_learning_rates_and_a_config_without_them_is_refused():
    from dataclasses import dataclass

    from motorsynergy.rl import TrainConfig
    from motorsynergy.rl.common.rundef import apply_overrides
    from motorsynergy.rl.registry import learning_rate_fields

    assert apply_overrides(TrainConfig(algo="td3"), ["lr=0.01"]).overrides == ("algo_config.actor_lr",
                                                                               "algo_config.critic_lr")

    @dataclass(frozen=True)
    class NoRates:
        lr: float = 1e-3

    with pytest.raises(MotorsynergyError, match="--lr: the config of 'x' declares no learning_rates"):
        learning_rate_fields(NoRates, "x", "--lr")
