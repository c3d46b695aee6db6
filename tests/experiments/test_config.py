"""One configuration for every command: generated flags, config files, tracking, the progress display.

The end-to-end test trains a 2-joint HalfCheetah (family name + ``joints``) through ``train``, then
repeats it from its ``run.json`` through ``run`` (train -> collect -> analyze) and compares the two
runs bit for bit; the rest needs no training.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import json
import struct
import typing
import warnings
from pathlib import Path

import numpy as np
import pytest

from motorsynergy import MotorsynergyError
from motorsynergy.cli import build_parser, main
from motorsynergy.cli._config_file import read_config_file
from motorsynergy.cli._options import ALGO_FIELD, Options, algo_config_types
from motorsynergy.cli._training import build_config, config_from_args
from motorsynergy.experiments.analyze import one_line_warnings
from motorsynergy.experiments.config import PipelineConfig
from motorsynergy.experiments.progress import Progress
from motorsynergy.experiments.tracking import Tracking
from motorsynergy.rl.common.config import TrainConfig

ROOT = Path(__file__).resolve().parents[2]


def _subparser(name: str) -> argparse.ArgumentParser:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[name]


def _config(command: str, argv: list[str]):
    parser = _subparser(command)
    args = parser.parse_args(argv)
    root, path = (TrainConfig, "") if command == "train" else (PipelineConfig, "train")
    values = config_from_args(args, args.options, root, path)
    values.pop("log", None) if command == "train" else None
    return build_config(root, values, "test", args.options)


# -- every field reachable ------------------------------------------------------------------------------
def _other_value(kind, default):
    """A valid value of ``kind`` that differs from ``default``."""
    if type(None) in typing.get_args(kind):
        kind = typing.get_args(kind)[0]
    origin = typing.get_origin(kind)
    if origin is typing.Literal:
        return next(c for c in typing.get_args(kind) if c != default)
    if origin is tuple:
        inner = typing.get_args(kind)[0]
        if typing.get_origin(inner) is typing.Literal:
            return typing.get_args(inner)[:2]
        return (3, 4) if inner is int else ("a", "b")
    if kind is bool:
        return not default
    if kind is int:
        return (default or 1) + 1
    if kind is float:
        return 0.5 * default if default else 0.5
    if kind is str:
        return "HC" if default is None else f"{default}x"
    if origin in (dict, typing.Mapping) or "Mapping" in str(kind):
        return {"start": 5}
    raise AssertionError(f"no test value for {kind}")


def _walk(cls, prefix=""):
    """(dotted path, kind, default) of every leaf field; algo_config fields per algorithm."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        kind = hints[f.name]
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        if dataclasses.is_dataclass(kind):
            yield from _walk(kind, f"{prefix}{f.name}.")
        elif f.name != ALGO_FIELD:
            yield f"{prefix}{f.name}", kind, default


def _argv(options: Options, path: str, value) -> list[str]:
    if path == "log":  # the shared hand-written --log flag
        return ["--log", *value]
    flag = next(f for f in options.flags if f.path == path)
    name = flag.names[-1]
    if isinstance(value, bool):
        return [name if value else "--no-" + name[2:]]
    if isinstance(value, tuple):
        return [name, *map(str, value)]
    if isinstance(value, dict):
        return [name, json.dumps(value)]
    return [name, str(value)]


def _get(config, path: str):
    for part in path.split("."):
        config = getattr(config, part)
    return tuple(config) if isinstance(config, list) else config


_NOT_FLAGS = {"overrides", "train.overrides"}  # set by --override (recorded changes on resume), not a flag
_FIXED = {"algo", "train.algo", "env_id", "train.env_id"}  # changed below, with the algorithm's own fields


@pytest.mark.parametrize("command", ["train", "run"])
@pytest.mark.parametrize("algo", sorted(algo_config_types()))
def test_every_config_field_is_reachable_from_flags_and_from_a_file(command, algo, tmp_path):
    root, prefix = (TrainConfig, "") if command == "train" else (PipelineConfig, "train.")
    options = _subparser(command).get_default("options")
    leaves = [(p, k, d) for p, k, d in _walk(root) if p not in _NOT_FLAGS | _FIXED]
    algo_type = algo_config_types()[algo]
    hints = typing.get_type_hints(algo_type)
    algo_leaves = [(f"{prefix}algo_config.{f.name}", hints[f.name], f.default)
                   for f in dataclasses.fields(algo_type)]
    wanted = {p: _other_value(k, d) for p, k, d in [*leaves, *algo_leaves]}
    argv = [f"--algo={algo}"]
    for path, value in wanted.items():
        argv += _argv(options, path, value)
    from_flags = _config(command, argv)
    nested: dict = {}
    for path, value in {**wanted, f"{prefix}algo": algo}.items():
        *heads, last = path.split(".")
        node = nested
        for head in heads:
            node = node.setdefault(head, {})
        node[last] = list(value) if isinstance(value, tuple) else value
    file = tmp_path / "config.json"
    file.write_text(json.dumps(nested))
    from_file = _config(command, ["--config", str(file)])
    for path, value in wanted.items():
        assert _get(from_flags, path) == value, path
        assert _get(from_file, path) == value, path


def test_train_and_run_list_the_same_training_flags_with_plain_help():
    train, run = (_subparser(c).get_default("options") for c in ("train", "run"))
    train_flags = {f.names for f in train.flags}
    run_flags = {f.names for f in run.flags if f.path.startswith("train.")}
    assert train_flags == run_flags
    assert {"--algo-config.gamma", "--algo-config.tau", "--algo-config.reward-scale",
            "--algo-config.target-entropy", "--algo-config.policy-noise", "--td3-variant", "--lr",
            "--seed-batching", "--name", "--no-progress"} <= {n for a in _subparser("run")._actions
                                                               for n in a.option_strings}
    for command in ("train", "run"):
        text = _subparser(command).format_help()
        for markup in ("``", ":func:", ":class:", "original-", "§", "DESIGN.md", "STYLE"):
            assert markup not in text, (command, markup)


def test_config_files_flags_override_and_unknown_keys_name_close_matches(tmp_path):
    toml = tmp_path / "c.toml"
    toml.write_text('env_id = "HalfCheetah"\nepochs = 5\n[algo_config]\nhidden = [8, 8]\n')
    config = _config("train", ["--config", str(toml), "--epochs", "7"])
    assert (config.env_id, config.epochs, config.algo_config.hidden) == ("HalfCheetah", 7, (8, 8))
    yaml = tmp_path / "c.yaml"
    yaml.write_text("train:\n  epocs: 3\n")
    with pytest.raises(MotorsynergyError, match="unknown key 'epocs' for TrainConfig; did you mean 'epochs'"):
        _config("run", ["--config", str(yaml)])
    yaml.write_text("train:\n  algo: sac\n  algo_config: {policy_noise: 0.1}\n")
    with pytest.raises(MotorsynergyError, match="policy_noise is a field of td3, not of sac"):
        _config("run", ["--config", str(yaml)])
    bad = tmp_path / "c.json"
    bad.write_text("{epochs: 3")
    with pytest.raises(MotorsynergyError, match="not valid JSON"):
        read_config_file(bad)


def test_the_worked_examples_of_docs_training_md_load():
    text = (ROOT / "docs" / "training.md").read_text(encoding="utf-8")
    blocks = {}
    for lang in ("toml", "yaml"):
        start = text.index(f"```{lang}\n") + len(lang) + 4
        blocks[lang] = text[start:text.index("```", start)]
    for lang, body in blocks.items():
        path = Path(f"{lang}-example.{lang}")
        values = (__import__("tomllib").loads(body) if lang == "toml" else __import__("yaml").safe_load(body))
        config = build_config(PipelineConfig, values, str(path), _subparser("run").get_default("options"))
        assert config.train.env_id and config.train.algo_config is not None, lang


def test_mistakes_fail_before_any_display_and_name_flags(capsys, tmp_path):
    assert main(["train", "--env", "HalfCheeta-Energy0-v0", "--results", str(tmp_path)]) == 2
    err = capsys.readouterr()
    assert "HalfCheetah-Energy0-v0" in err.err and "[train]" not in err.out + err.err
    assert "HalfCheetah-v3" not in err.err and "motorsynergy/" not in err.err
    assert main(["train", "--epochs", "0", "--results", str(tmp_path)]) == 2
    assert "pass a positive --epochs" in capsys.readouterr().err
    assert main(["train", "--algo-config.tau", "0", "--results", str(tmp_path)]) == 2
    assert "--algo-config.tau" in capsys.readouterr().err
    with pytest.raises(SystemExit) as stop:
        main(["trian", "--env", "x"])
    assert stop.value.code == 2 and "did you mean train" in capsys.readouterr().err


# -- tracking -------------------------------------------------------------------------------------------
def _read_events(folder: Path) -> dict[str, list[tuple[int, float]]]:
    """The scalars of TensorBoard event files, read with the TFRecord framing and the Event protobuf."""
    from tensorboardX.proto import event_pb2

    scalars: dict[str, list[tuple[int, float]]] = {}
    for path in sorted(folder.glob("events.out.tfevents.*")):
        data = path.read_bytes()
        pos = 0
        while pos < len(data):
            (length,) = struct.unpack("<Q", data[pos : pos + 8])
            event = event_pb2.Event.FromString(data[pos + 12 : pos + 12 + length])
            pos += 12 + length + 4
            for value in event.summary.value:
                scalars.setdefault(value.tag, []).append((event.step, value.simple_value))
    return scalars


def test_tensorboard_event_file_holds_the_rows(tmp_path):
    pytest.importorskip("tensorboardX", reason="the tracking extra (tensorboardX) is not installed")
    run = tmp_path / "exp" / "env" / "sac" / "seed-1"
    tracking = Tracking(["tensorboard"])
    run.mkdir(parents=True)
    (run / "progress.csv").write_text("epoch,env_steps\n1,1300\n2,1600\n")  # warm-up 1000, epochs of 300
    for epoch in (1, 2):
        tracking.log_epoch(run, {"epoch": epoch, "env_steps": 1000 + 300 * epoch, "train/sps": 10.0 * epoch,
                                 "eval/energy_mean": 0.25, "seed": 1})
    logged = tracking.log_synergy(run, [{"Checkpoint": "C2", "Surface Area": "0.5", "P": "nan"},  # as in the csv
                                        {"Checkpoint": "C7", "Surface Area": "0.1"}])  # an epoch with no steps
    tracking.close()
    assert logged == 1
    scalars = _read_events(run / "tensorboard")
    # the step is the env steps (not the epoch), for training and synergy values alike
    assert scalars["train/sps"] == [(1300, 10.0), (1600, 20.0)] and scalars["eval/energy_mean"][0] == (1300, 0.25)
    assert scalars["synergy/SA"] == [(1600, 0.5)] and "synergy/P" not in scalars  # NaN left out; tidy names


def test_the_tensorboard_viewer_reads_the_event_files(tmp_path):
    """The viewer of the `tensorboard` extra (its own reader, not ours) sees the scalars at their env steps."""
    pytest.importorskip("tensorboard", reason="the tensorboard extra is not installed")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run = tmp_path / "exp" / "env" / "sac" / "seed-1"
    tracking = Tracking(["tensorboard"])
    tracking.log_epoch(run, {"epoch": 1, "env_steps": 1300, "eval/ori_return_mean": -5.0})
    tracking.close()
    events = EventAccumulator(str(run / "tensorboard"))
    events.Reload()
    assert [(s.step, s.value) for s in events.Scalars("eval/ori_return_mean")] == [(1300, -5.0)]


def test_wandb_offline_writes_its_run_folder(tmp_path, monkeypatch):
    pytest.importorskip("wandb", reason="the wandb extra is not installed (pip install 'motorsynergy[wandb]')")
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    run = tmp_path / "exp" / "env" / "sac" / "seed-1"
    run.mkdir(parents=True)
    tracking = Tracking(["wandb"], config={"epochs": 2})
    tracking.log_epoch(run, {"epoch": 1, "env_steps": 1300, "train/sps": 10.0, "eval/return_mean": 1.5})
    tracking.close()
    runs = list((run / "wandb").glob("offline-run-*"))
    assert len(runs) == 1 and any(runs[0].glob("*.wandb"))


# -- the progress display --------------------------------------------------------------------------------
def test_plain_lines_are_few_and_the_rate_leaves_out_the_compiled_first_item():
    out = io.StringIO()
    tracker = Progress(out).stage("train", "env/sac/seed-1", 3000, unit="epoch", exclude_first=True)
    tracker.done_item("epoch 1", 60.0, {"P": 1.0})  # compilation + warm-up: not in the rate
    for epoch in range(2, 3001):
        tracker.done_item(f"epoch {epoch}", 2.0, {"P": float(epoch), "E": 0.5})
        if epoch == 11:
            assert tracker._eta() == pytest.approx(2.0 * (3000 - 11))
    lines = [line for line in out.getvalue().splitlines() if "epoch" in line and "(" in line]
    assert 100 <= len(lines) <= 102  # one per percent, not one per epoch
    assert lines[-1].endswith("2.0 s  P 3000.0  E 0.5")


def test_bars_on_a_terminal_show_rate_time_left_p_and_e():
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    out = Terminal()
    tracker = Progress(out).stage("train", "env/sac/seed-1", 10, unit="epoch", exclude_first=True)
    tracker.done_item("epoch 1", 30.0, {"P": 1.0, "E": 2.0})
    tracker.done_item("epoch 2", 3.0, {"P": 12.5, "E": 0.25})
    text = out.getvalue()
    assert "\r" in text and "2/10" in text and "3.0 s/epoch" in text and "~24 s left" in text
    assert "P 12.5" in text and "E 0.2" in text


def test_analysis_warnings_become_one_line(tmp_path):
    table = tmp_path / "run" / "synergy.csv"
    table.parent.mkdir()
    table.write_text("Checkpoint,Surface Area,P,PI,E,PP,PPI,Spatial area\n"
                     "C2,nan,1,1,1,1,1,nan\nC1,0.5,1,1,1,1,1,0.4\n")
    lines: list[str] = []
    with warnings.catch_warnings(record=True) as leaked:
        warnings.simplefilter("always")
        with one_line_warnings(lines.append, "env/sac/seed-1", lambda: [table]):
            for _ in range(3):
                warnings.warn("checkpoint 2: invalid value encountered in divide", RuntimeWarning, stacklevel=1)
    assert not leaked and len(lines) == 1
    assert "3 numerical warning(s)" in lines[0] and "NaN areas at checkpoints run: C2" in lines[0]
    assert "invalid value encountered in divide" in lines[0]


# -- end to end: one resolver, run.json as a config -------------------------------------------------------
_TINY = ["--epochs", "2", "--epoch-length", "60", "--warmup-steps", "60", "--batch-size", "16",
         "--buffer-size", "1000", "--hidden", "8", "8", "--eval-episodes", "1", "--checkpoint-every", "1"]
_WINDOW = {"window": "fixed", "start": 0, "length": 40, "desired_dist": None, "x_speed_index": None}


def _progress(run: Path) -> list[dict[str, str]]:
    with open(run / "progress.csv", newline="") as handle:
        return [{k: v for k, v in row.items() if not k.startswith(("time/", "wall_time", "train/sps"))}
                for row in csv.DictReader(handle)]


def test_family_name_with_joints_through_train_and_run_json_repeated_by_run(tmp_path, capsys):
    pytest.importorskip("tensorboardX", reason="the tracking extra (tensorboardX) is not installed")
    results = str(tmp_path)
    joints = '["bthigh", "fthigh"]'
    assert main(["train", "--env", "HalfCheetah", "--set", f"joints={joints}", *_TINY, "--results", results,
                 "--experiment", "a", "--log", "tensorboard"]) == 0
    run_a = tmp_path / "a" / "HalfCheetah" / "sac" / "seed-1"
    meta = json.loads((run_a / "run.json").read_text())
    assert meta["analysis_agent"] == "HC2dof" and meta["env_kwargs"] == {"joints": ["bthigh", "fthigh"]}
    scalars = _read_events(run_a / "tensorboard")
    assert {"train/sps", "eval/ori_return_mean", "eval/energy_mean", "train/critic_loss"} <= set(scalars)
    assert [v for _, v in scalars["epoch"]] == [1, 2]
    assert [s for s, _ in scalars["epoch"]] == [v for _, v in scalars["env_steps"]]  # the step is env steps

    # run.json as the config of `run`: the same training (bit-equal), then collect and analyse
    assert main(["run", "--config", str(run_a / "run.json"), "--experiment", "b", "--episodes", "10",
                 "--steps", "50", "--collect-seed", "5", "--analysis", json.dumps(_WINDOW),
                 "--stages", "train", "collect", "analyze", "--no-progress"]) == 0
    run_b = tmp_path / "b" / "HalfCheetah" / "sac" / "seed-1"
    assert _progress(run_b) == _progress(run_a)
    assert json.loads((run_b / "run.json").read_text())["analysis_agent"] == "HC2dof"
    # the collect command on the first run builds the same 2-joint env from run.json: the same rollouts
    assert main(["collect", str(run_a), "--episodes", "10", "--steps", "50", "--seed", "5"]) == 0
    with np.load(run_b / "rollouts" / "000002.npz", allow_pickle=False) as b, \
            np.load(run_a / "rollouts" / "000002.npz", allow_pickle=False) as a:
        assert b["actions"].shape == (10, 50, 2) and np.array_equal(a["actions"], b["actions"], equal_nan=True)
    with open(run_b / "synergy.csv", newline="") as handle:
        assert len(list(csv.DictReader(handle))) == 2
