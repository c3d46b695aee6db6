"""The `motorsynergy envs` and `motorsynergy show` subcommands."""

from __future__ import annotations

import struct
import zlib

import numpy as np

from motorsynergy.cli import main


def test_envs_lists_ids_with_sizes(capsys):
    assert main(["envs", "HalfCheetah-Energy0-v0", "AntRun-Energy0-v0", "RealArm7dof-Energy0-v5"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split() == ["id", "body", "dof", "obs", "act", "task", "energy_weight", "agent", "paper"]
    rows = {line.split()[0]: line.split() for line in out[1:]}
    assert rows["HalfCheetah-Energy0-v0"][1:5] == ["half_cheetah", "6", "17", "6"]
    assert rows["AntRun-Energy0-v0"][1:5] == ["long_ant", "8", "111", "8"]
    assert main(["envs", "--describe", "RealArm7dof-Energy0-v5"]) == 0
    described = capsys.readouterr().out
    assert "| 0 | s_abduction | [-1.57, 0.7] | 25 | 5 |" in described
    assert "energy_weight=0.0" in described  # shown for every id, also where the id leaves the default


def test_envs_filters_by_substring_and_glob_and_shows_the_energy_weight(capsys):
    assert main(["envs", "ant"]) == 0  # any case, part of an id
    ids = [line.split()[0] for line in capsys.readouterr().out.splitlines()[1:]]
    assert ids == ["AntRun-Energy0-v0", "AntSquaT-Energy0-v0", "AntSquaTRedundant-Energy0-v0", "Ant-Energy0-v0",
                   "Ant-EnergyPoint5-v0", "Ant-EnergyOne-v0", "Ant-EnergyOnePoint5-v0", "Ant-EnergyTwo-v0",
                   "AntHeavy-Energy0-v0"]  # the reference's other ant ids follow its paper ids
    assert main(["envs", "HalfCheetah-Energy[OT]*"]) == 0
    rows = {line.split()[0]: line.split() for line in capsys.readouterr().out.splitlines()[1:]}
    assert {k: v[6] for k, v in rows.items()} == {
        "HalfCheetah-EnergyOne-v0": "1", "HalfCheetah-EnergyOnePoint5-v0": "1.5", "HalfCheetah-EnergyTwo-v0": "2"}
    assert main(["envs", "Antt*"]) == 2
    assert "no environment id matches 'Antt*'" in capsys.readouterr().err


def test_describe_names_every_body_of_the_ant(capsys):
    assert main(["envs", "--describe", "AntRun-Energy0-v0"]) == 0
    masses = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ") and "kg" not in line]
    assert not any(line.startswith("| world |") for line in masses)
    assert "| (body 4, in aux_1) | 0.1387 |" in masses


def test_envs_unknown_id_exits_with_closest(capsys):
    assert main(["envs", "HalfCheeta-Energy0-v0"]) == 2
    assert "HalfCheetah-Energy0-v0" in capsys.readouterr().err
    assert main(["show", "HalfCheetah-v9", "-o", "x.png"]) == 2
    err = capsys.readouterr().err  # no retired Gymnasium versions, no motorsynergy/-prefixed duplicates
    assert "HalfCheetah-v5" in err and "HalfCheetah-v3" not in err and "motorsynergy/" not in err
    assert main(["show", "HalfCheetah", "--set", "bogus=1", "-o", "x.png"]) == 2
    err = capsys.readouterr().err  # users see task and body parameters, not the plumbing
    assert "energy_weight" in err and not any(f"'{p}'" in err for p in ("args", "kwargs", "render_mode"))
    assert main(["show", "HalfCheetah", "--set", "width=100", "-o", "x.png"]) == 2
    assert "--set width=... is an option of the image" in capsys.readouterr().err


def _read_png(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, (w, h) = 8, b"", (0, 0)
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        tag, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]
        if tag == b"IHDR":
            w, h = struct.unpack(">II", body[:8])
        elif tag == b"IDAT":
            idat += body
        pos += 12 + length
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + 3 * w)
    return raw[:, 1:].reshape(h, w, 3)


def test_show_renders_a_non_blank_png(tmp_path, capsys):
    out = tmp_path / "hc.png"
    assert main(["show", "HalfCheetah-Energy0-v0", "-o", str(out), "--width", "64", "--height", "48"]) == 0
    image = _read_png(out)
    assert image.shape == (48, 64, 3)
    assert image.std() > 5.0  # not a blank frame
    assert "wrote" in capsys.readouterr().out


def test_docs_worked_example_runs(tmp_path):
    """The user-XML example of docs/bodies.md runs as written (XML, Python, JSON file, CLI)."""
    import re
    import subprocess
    import sys
    from pathlib import Path

    text = (Path(__file__).parents[2] / "docs" / "bodies.md").read_text()
    section = text[text.index("## Worked example") :]
    blocks = dict(re.findall(r"```(xml|python|json)\n(.*?)```", section, flags=re.S))
    (tmp_path / "crawler.xml").write_text(blocks["xml"])
    (tmp_path / "agents.json").write_text(blocks["json"])
    src = str(Path(__file__).parents[2] / "src")
    out = subprocess.run([sys.executable, "-c", blocks["python"]], cwd=tmp_path, capture_output=True, text=True,
                         env={"PYTHONPATH": src, "PATH": "/usr/bin:/bin"})  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "Crawler"
    assert main(["envs", "--agents", str(tmp_path / "agents.json"), "Crawler-Energy0-v0"]) == 0
