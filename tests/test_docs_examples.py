"""The docs' worked examples of extending the product, run as they are written: each block marked
``<!-- example: NAME -->`` in docs/*.md is one module (``NAME.py``) plus its one registration line, and the
product then uses it end to end (docs/architecture.md, 'Extending')."""

from __future__ import annotations

import importlib
import re
import sys
from pathlib import Path

import numpy as np
import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _example(name: str) -> str:
    for page in sorted(DOCS.glob("*.md")):
        text = page.read_text(encoding="utf-8")
        match = re.search(rf"<!-- example: {name} -->\n```python\n(.*?)```", text, re.S)
        if match:
            return match.group(1)
    raise AssertionError(f"no example {name!r} in docs/*.md")


def _import_example(name: str, tmp_path: Path, monkeypatch) -> object:
    (tmp_path / f"{name}.py").write_text(_example(name), encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop(name, None)
    return importlib.import_module(name)


#: One id of every reward family (run, squat, track, ant, locomotion).
FAMILY_IDS = ("HalfCheetah-Energy0-v0", "HalfCheetahSquat4dof-EnergyAlt-v0", "RealArm3dof-Energy0-v0",
              "AntRun-Energy0-v0", "Walker2d-Energy0-v0")


@pytest.fixture
def my_terms(tmp_path, monkeypatch):
    from motorsynergy.tasks.terms import unregister_term

    module = _import_example("my_terms", tmp_path, monkeypatch)
    yield module
    unregister_term("reward_displacement")


@pytest.mark.parametrize("env_id", FAMILY_IDS)
def test_a_reward_term_module_adds_the_term_to_every_family(my_terms, env_id):
    import motorsynergy.tasks as tasks

    rng = np.random.default_rng(3)
    plain, weighted = tasks.make(env_id), tasks.make(env_id, displacement_cost_weight=0.5)
    plain.reset(seed=4)
    weighted.reset(seed=4)
    qadr = weighted.unwrapped._qadr
    for _ in range(5):
        action = rng.uniform(-1, 1, plain.action_space.shape)
        before = weighted.unwrapped.data.qpos[qadr].copy()
        _, r_plain, _, _, info_plain = plain.step(action)
        _, r_weighted, _, _, info = weighted.step(action)
        dtheta = weighted.unwrapped.data.qpos[qadr] - before  # independent of the env's own bookkeeping
        expected = -0.5 * float(dtheta @ dtheta)
        assert info["reward_displacement"] == pytest.approx(expected, rel=1e-12, abs=1e-15)
        assert r_weighted == pytest.approx(r_plain + expected, rel=1e-12, abs=1e-12)
        assert info["ori_reward"] == pytest.approx(info_plain["ori_reward"] + expected, rel=1e-12, abs=1e-12)
    assert "displacement_cost_weight" in type(weighted.unwrapped).task_parameters()


def test_a_body_variant_is_one_registration_and_analyses_by_its_declared_agent(tmp_path, monkeypatch):
    import motorsynergy.tasks as tasks
    from motorsynergy.rundata import Rollouts
    from motorsynergy.synergy.checkpoint_analysis import analyze_checkpoint
    from motorsynergy.synergy.settings import analysis_settings

    try:
        module = _import_example("my_cheetah", tmp_path, monkeypatch)
        env = tasks.make(module.LONG.env_id)
        base = tasks.make("HalfCheetah-Energy0-v0")
        info = env.unwrapped.task_info
        assert info.analysis_agent == "HC" and info.n_joints == 6
        assert env.unwrapped.total_mass == pytest.approx(1.2 * base.unwrapped.total_mass)
        reduced = tasks.make("HalfCheetahLong", joints=["bthigh", "fthigh"])
        assert reduced.unwrapped.task_info.analysis_agent == "HC2dof"
        # a checkpoint of it analyses with the declared agent's settings, its distance window from the recorded
        # root velocity (no observation index involved)
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        n, t = 3, 400
        actions, speed = rng.uniform(-1, 1, (n, t, 6)), np.empty((n, t))
        for e in range(n):
            env.reset(seed=e)
            for step in range(t):
                *_, step_info = env.step(actions[e, step])
                speed[e, step] = step_info["root_x_velocity"]
        rollouts = Rollouts(actions, np.full((n, t, 17), np.nan), np.full(n, t), 1,
                            info={"root_x_velocity": speed})
        settings = analysis_settings(info.analysis_agent).replace(n_episodes=n, n_components=2, start=50)
        result = analyze_checkpoint(rollouts, settings)
        assert result.window.start == 50 and 1 <= result.window.length
    finally:
        tasks.unregister_agent("HalfCheetahLong-Energy0-v0")
    assert "HalfCheetahLong-Energy0-v0" not in tasks.ENV_SPECS


def test_a_figure_kind_module_appears_in_plot_and_on_the_report_page(tmp_path, monkeypatch):
    from motorsynergy.plots.kinds import KINDS, draw, report_kinds, unregister_kind
    from motorsynergy.report import write_report
    from motorsynergy.report.synthetic import make_synthetic_experiment

    try:
        module = _import_example("my_figures", tmp_path, monkeypatch)
        assert module.FINAL_P in KINDS and report_kinds("groups")[-1].name == "final-p"
        root = make_synthetic_experiment(tmp_path / "exp")
        result = write_report(root, kinds=["final-p", "synergy-bars"])
        assert result.figures == ["synergy-bars", "final-p"]  # in report order
        page = result.path.read_text(encoding="utf-8")
        assert "P of every run, one point per seed" in page
        from motorsynergy.plots import groups_from

        assert draw("final-p", groups_from([str(root)])).axes[0].get_ylabel() == "final P (return)"
    finally:
        unregister_kind("final-p")
    assert all(k.name != "final-p" for k in KINDS)


def test_an_algorithm_module_trains_and_its_own_learning_rate_field_takes_lr(tmp_path, monkeypatch):
    from motorsynergy.rl import TrainConfig, load_policy, train
    from motorsynergy.rl.registry import get_algorithm, unregister

    try:
        module = _import_example("my_ddpg", tmp_path, monkeypatch)
        assert get_algorithm("ddpg") is module.DDPG
        from motorsynergy.cli import build_parser
        from motorsynergy.cli._training import config_from_args
        from motorsynergy.cli.train import _options

        args = build_parser("train").parse_args(["train", "--env", "Pendulum-v1", "--algo", "ddpg",
                                                 "--lr", "0.01"])
        values = config_from_args(args, _options(), TrainConfig, "")
        assert values["algo_config"] == {"lr": 0.01}  # its own field, named by learning_rates
        args = build_parser("train").parse_args(["train", "--env", "Pendulum-v1", "--algo", "ddpg",
                                                 "--algo-config.noise", "0.2"])
        assert config_from_args(args, _options(), TrainConfig, "")["algo_config"] == {"noise": 0.2}
        config = TrainConfig(env_id="Pendulum-v1", algo="ddpg",
                             algo_config=module.DDPGConfig(hidden=(16, 16), warmup_steps=100, lr=3e-3),
                             epochs=2, epoch_length=200, batch_size=32, buffer_size=1000, eval_episodes=1,
                             checkpoint_every=1, results=str(tmp_path / "results"), experiment="ddpg")
        run = train(config)[0]
        policy = load_policy(run / "checkpoints" / "000002")
        actions = np.asarray(policy.act(np.zeros((4, 3), np.float32)))
        assert actions.shape == (4, 1) and np.all(np.abs(actions) <= 1) and policy.algo == "ddpg"
        from motorsynergy.rundata import read_run_json

        assert read_run_json(run)["target_speed"] is None  # a Gymnasium env: no task, no target speed
    finally:
        unregister("ddpg")


def test_a_term_for_some_families_only_and_the_registrations_refused():
    import motorsynergy.tasks as tasks
    from motorsynergy.errors import MotorsynergyError
    from motorsynergy.plots.kinds import Kind, register_kind
    from motorsynergy.tasks.arm import ArmEnv
    from motorsynergy.tasks.terms import RewardTerm, register_term, unregister_term

    term = RewardTerm("reward_arm_only", "arm_only_weight", raw=lambda env, applied, dtheta: 1.0)
    try:
        register_term(term, families=(ArmEnv,))
        arm = tasks.make("VA4dof-Energy0-v0")
        arm.reset(seed=0)
        assert arm.step(np.zeros(4))[4]["reward_arm_only"] == 0.0  # weight 0 by default: off
        cheetah = tasks.make("HalfCheetah-Energy0-v0")
        cheetah.reset(seed=0)
        assert "reward_arm_only" not in cheetah.step(np.zeros(6))[4]
        with pytest.raises(MotorsynergyError, match="unknown parameter"):
            tasks.make("HalfCheetah-Energy0-v0", arm_only_weight=1.0)  # not a keyword of the other families
        with pytest.raises(MotorsynergyError, match="already registered"):
            register_term(RewardTerm("reward_other", "arm_only_weight", raw=term.raw))
    finally:
        unregister_term("reward_arm_only")
    with pytest.raises(MotorsynergyError, match="raw function"):
        register_term(RewardTerm("reward_none", "none_weight"))
    with pytest.raises(MotorsynergyError, match="takes"):
        register_kind(Kind("bad", "summary:synergy_bars", "runs", "s", "c"))
    with pytest.raises(MotorsynergyError, match="already registered"):
        register_kind(Kind("energy", "summary:synergy_bars", "groups", "s", "c"))


def test_a_command_is_one_module_in_the_cli_package(tmp_path, monkeypatch, capsys):
    import motorsynergy.cli as cli

    (tmp_path / "say_hello.py").write_text(_example("say_hello"), encoding="utf-8")
    monkeypatch.setattr(cli, "__path__", [*cli.__path__, str(tmp_path)])  # as if the file were in cli/
    monkeypatch.delitem(sys.modules, "motorsynergy.cli.say_hello", raising=False)
    try:
        assert "say-hello" in cli.build_parser().format_help()
        assert cli.main(["say-hello", "you", "--times", "2"]) == 0
        assert capsys.readouterr().out == "hello you hello you\n"
    finally:
        sys.modules.pop("motorsynergy.cli.say_hello", None)
