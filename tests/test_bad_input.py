"""Bad input to the commands (docs/reliability.md, 'Round 3 of the off-the-happy-path cases'): wrong types
are one clear error, never a silent reinterpretation; the envs and synergy commands say what they mean once;
plans refuse runs whose job files would collide."""

from __future__ import annotations

import pytest

from motorsynergy.cli import main
from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.plan_file import load_plan
from motorsynergy.rl import SACConfig, TD3Config, TrainConfig
from motorsynergy.tasks.catalog import filter_ids


@pytest.mark.parametrize(("make", "message"), [
    (lambda: TrainConfig(epochs=1.5), "epochs must be a whole number, got 1.5"),
    (lambda: TrainConfig(epochs=True), "epochs must be a whole number, got True"),
    (lambda: TrainConfig(epochs="two"), "epochs must be a whole number, got 'two'"),
    (lambda: TrainConfig(epochs=float("inf")), "epochs must be a whole number"),
    (lambda: SACConfig(hidden="64"), "hidden must be a list of whole numbers, got '64'"),
    (lambda: SACConfig(actor_lr="fast"), "actor_lr must be a number, got 'fast'"),
    (lambda: TD3Config(policy_delay=2.5), "policy_delay must be a whole number"),
    (lambda: TrainConfig(eval_episodes=None), "eval_episodes must be a whole number"),
])
def test_a_wrong_type_is_one_clear_error(make, message):
    with pytest.raises(MotorsynergyError, match=message):
        make()


def test_right_types_still_pass():
    import numpy as np

    assert TrainConfig(epochs=np.int64(3), seeds=[1, 2]).epochs == 3  # numpy integers and lists are fine
    assert SACConfig(hidden=[64, 64], actor_lr=1, target_entropy=None).hidden == (64, 64)


PLAN = """[plan]
name = "typed"

[scales.s]
epochs = 2

[[runs]]
name = "A"
env_id = "VA-Energy0-v0"
"""


@pytest.mark.parametrize(("change", "message"), [
    (("epochs = 2", "epochs = 1.5"), "epochs must be a whole number"),
    (("epochs = 2", 'epochs = 2\nalgo_config = { hidden = "64" }'), "hidden must be a list of whole numbers"),
    (("epochs = 2", "epochs = 2\nbatch_size = true"), "batch_size must be a whole number"),
    (('name = "A"\nenv_id = "VA-Energy0-v0"', 'name = "a b"\nenv_id = "VA-Energy0-v0"\n\n[[runs]]\nname = "a-b"\n'
      'env_id = "VA4dof-Energy0-v0"'), "would share the job files jobs/a-b-seed-K.log"),
])
def test_a_plan_with_a_wrong_type_or_colliding_names_fails_when_loaded(tmp_path, change, message):
    path = tmp_path / "plan.toml"
    path.write_text(PLAN.replace(*change))
    with pytest.raises(MotorsynergyError, match=message):
        load_plan(path)


def test_envs_globs_match_any_case_and_errors_name_the_command_once(capsys):
    assert "AntSquaT-Energy0-v0" in filter_ids(["*Squat*"])
    assert main(["envs", "zzzq"]) == 2
    err = capsys.readouterr().err
    assert err.count("motorsynergy envs") == 1 and "no environment id matches 'zzzq'" in err


def test_envs_set_without_describe_is_refused(capsys):
    assert main(["envs", "--set", "abc"]) == 2
    assert "--describe" in capsys.readouterr().err


def test_synergy_help_shows_percent_once(capsys):
    with pytest.raises(SystemExit):
        main(["synergy", "--help"])
    out = capsys.readouterr().out
    assert "90 %" in out and "%%" not in out


# ------------------------------------------------------------------------------------------ EMG synergy files
def _nmf_file(tmp_path, name, k, seed=0):
    import numpy as np

    rng = np.random.default_rng(seed)
    w = rng.uniform(size=(4, 6))  # 4 planted synergies over 6 channels
    c = rng.uniform(size=(3, 200, 4))
    path = tmp_path / f"{name}.npy"
    np.save(path, c @ w + 0.01 * rng.uniform(size=(3, 200, 6)))
    out = tmp_path / f"{name}.npz"
    assert main(["synergy", str(path), "--type", "spatial", "--method", "nmf", "--save-synergies", str(out),
                 "--k", str(k), "-o", str(tmp_path / f"{name}.csv")]) == 0
    return out


def test_similarity_of_nmf_files_uses_their_own_method_and_k(tmp_path, capsys):
    a, b = _nmf_file(tmp_path, "a", 4), _nmf_file(tmp_path, "b", 4)
    capsys.readouterr()
    assert main(["similarity", str(a), str(b), "-o", str(tmp_path / "s.csv")]) == 0
    out = capsys.readouterr().out
    assert "spatial nmf synergies, k = 4" in out
    assert float(out.split(f"{b}: ")[1].split()[0]) > 0.99  # the same data: the same 4 synergies


def test_similarity_never_drops_a_synergy_silently(tmp_path, capsys):
    a, b = _nmf_file(tmp_path, "a", 4), _nmf_file(tmp_path, "b", 3)
    capsys.readouterr()
    assert main(["similarity", str(a), str(b), "-o", str(tmp_path / "s.csv")]) == 2
    assert "k = 4" in capsys.readouterr().err
    assert main(["similarity", str(a), str(b), "--k", "3", "-o", str(tmp_path / "s.csv")]) == 0
    assert "holds 4 synergies; only its first 3 are compared" in capsys.readouterr().out


def test_nmf_tables_hold_what_applies_and_never_overwrite_the_pca_one(tmp_path):
    import numpy as np

    data = np.random.default_rng(1).uniform(size=(2, 100, 5))
    path = tmp_path / "emg.npy"
    np.save(path, data)
    assert main(["synergy", str(path), "--type", "spatial", "--method", "nmf", "--max-iter", "50"]) == 0
    assert main(["synergy", str(path), "--type", "spatial"]) == 0
    nmf = (tmp_path / "emg.spatial.nmf.synergy.csv").read_text().splitlines()
    pca = (tmp_path / "emg.spatial.pca.synergy.csv").read_text().splitlines()
    assert nmf[0] == "k,vaf,min_channel_vaf" and pca[0] == "k,r2,vaf,r2_reference,min_channel_vaf"


def test_saving_synergies_says_which_k_and_why_when_the_criteria_disagree(tmp_path, capsys):
    import numpy as np

    rng = np.random.default_rng(3)
    w = rng.uniform(size=(4, 8))
    w[3] = 0.0
    w[3, 7] = 0.3  # a fourth synergy that only one quiet channel needs
    data = rng.uniform(size=(3, 300, 4)) @ w
    path = tmp_path / "emg.npy"
    np.save(path, data)
    assert main(["synergy", str(path), "--type", "spatial", "--save-synergies", str(tmp_path / "w.npz")]) == 0
    out = capsys.readouterr().out
    counts = out.split("number of synergies: ")[1].splitlines()[0]
    ks = {int(part.split("k = ")[1].split(";")[0]) for part in counts.split(": ")[1:] if "k = " in part}
    assert len(ks) > 1  # this data: VAF and per-channel say 2, the knee 3
    assert "(k = 2: the VAF criterion, the default; the criteria disagree, pass --k to choose)" in out
    assert main(["synergy", str(path), "--type", "spatial", "--save-synergies", str(tmp_path / "w.npz"),
                 "--k", "3"]) == 0
    assert "(k = 3: chosen with --k)" in capsys.readouterr().out


def test_a_binary_plan_or_config_file_is_one_clear_error(tmp_path, capsys):
    binary = bytes(range(256)) * 4
    (tmp_path / "plan.toml").write_bytes(binary)
    with pytest.raises(MotorsynergyError, match="not a text file"):
        load_plan(tmp_path / "plan.toml")
    (tmp_path / "train.toml").write_bytes(binary)
    assert main(["train", "--config", str(tmp_path / "train.toml")]) == 2
    assert "not a text file" in capsys.readouterr().err


@pytest.mark.parametrize(("name", "text"), [
    ("train.json", '{"epochs": 2, "epochs": 5}'),
    ("train.yaml", "epochs: 2\nepochs: 5\n"),
])
def test_a_key_given_twice_in_a_config_file_is_refused(tmp_path, capsys, name, text):
    (tmp_path / name).write_text(text)
    assert main(["train", "--config", str(tmp_path / name)]) == 2
    assert "appear twice" in capsys.readouterr().err


def test_synergy_refuses_strings_complex_values_and_lying_headers(tmp_path, capsys):
    import numpy as np

    np.save(tmp_path / "s.npy", np.array([[["a", "b"]] * 5] * 2))
    np.save(tmp_path / "c.npy", np.ones((2, 5, 2)) * (1 + 1j))
    header = np.lib.format.header_data_from_array_1_0(np.zeros((2, 5, 2)))
    header["shape"] = (2, 10**12, 80)  # about 9.5 TiB of float64 claimed
    with open(tmp_path / "big.npy", "wb") as f:
        np.lib.format.write_array_header_1_0(f, header)
        f.write(b"\0" * 160)
    for name, message in (("s", "holds strings"), ("c", "complex numbers"), ("big", "the header claims")):
        assert main(["synergy", str(tmp_path / f"{name}.npy"), "--type", "spatial"]) == 2
        assert message in capsys.readouterr().err


@pytest.mark.parametrize("kind", ["spatial", "spatiotemporal"])
def test_plot_draws_a_saved_synergy_file(tmp_path, capsys, kind):
    import numpy as np

    rng = np.random.default_rng(1)
    data = np.abs(rng.normal(size=(4, 120, 3))) @ rng.uniform(size=(3, 6))
    np.save(tmp_path / "emg.npy", data)
    saved = tmp_path / "emg.npz"
    assert main(["synergy", str(tmp_path / "emg.npy"), "--type", kind, "--save-synergies", str(saved),
                 "--k", "2"]) == 0
    out = tmp_path / "fig.png"
    assert main(["plot", "synergies", str(saved), "-o", str(out), "--png-only"]) == 0
    assert out.is_file() and out.stat().st_size > 10_000
    capsys.readouterr()
    assert main(["plot", "--list"]) == 0
    assert "a saved synergy file" in capsys.readouterr().out


def test_plot_of_a_synergy_file_needs_one_npz(tmp_path, capsys):
    assert main(["plot", "synergies", str(tmp_path / "a.csv")]) != 0
    assert "draws one synergy file" in capsys.readouterr().err


def test_pca_synergies_are_drawn_with_their_largest_loading_positive():
    import numpy as np

    from motorsynergy.plots.synergy_file import oriented

    rng = np.random.default_rng(0)
    w, c = rng.normal(size=(3, 5)), rng.normal(size=(2, 10, 3))
    w[1] = -np.abs(w[1])  # a synergy whose loadings are all negative
    w2, c2 = oriented(w, c, "spatial")
    big = np.abs(w2).argmax(axis=1)
    assert (w2[np.arange(3), big] > 0).all()
    np.testing.assert_allclose(c2 @ w2, c @ w)  # the reconstruction is unchanged


def test_more_components_than_collected_episodes_fail_before_any_training(tmp_path, capsys):
    plan = tmp_path / "plan.toml"
    plan.write_text("""[plan]
name = "few"

[scales.s]
epochs = 2
checkpoint_every = 1
collect = { n_episodes = 5, n_steps = 1000 }

[[runs]]
name = "arm"
env_id = "VA4dof-Energy0-v0"
""")
    assert main(["plan", str(plan), "--scale", "s", "--no-measure", "--results", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "run 'arm' at scale 's'" in err and "asks for 9 spatiotemporal components" in err
    assert "only 5 episodes" in err and "--episodes 9" in err
    assert main(["reproduce", str(plan), "--scale", "s", "--results", str(tmp_path)]) == 2
    assert "asks for 9 spatiotemporal components" in capsys.readouterr().err
    assert not (tmp_path / "few-s").exists()  # nothing trained, nothing written


@pytest.mark.parametrize("flag", ["--n-episodes", "--episodes"])
def test_the_collection_flags_carry_the_config_keys_name(flag):
    from motorsynergy.cli import build_parser
    from motorsynergy.cli._training import config_from_args
    from motorsynergy.cli.run import _options
    from motorsynergy.experiments import PipelineConfig

    args = build_parser("run").parse_args(["run", "--env", "VA4dof-Energy0-v0", flag, "7", "--n-steps", "300"])
    values = config_from_args(args, _options(), PipelineConfig, "train")  # the values, by config key
    assert values["collect"] == {"n_episodes": 7, "n_steps": 300}
    from motorsynergy.cli.collect import OPTIONS

    collect = build_parser("collect").parse_args(["collect", "run-folder", flag, "4"])
    assert OPTIONS.values(collect) == {"n_episodes": 4}  # flags generated from CollectConfig
