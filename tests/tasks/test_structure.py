"""The task layer's structure: one split of body and task keywords, declared body requirements, no side effects."""

from __future__ import annotations

import inspect
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from motorsynergy import MotorsynergyError
from motorsynergy.tasks import BodyEnv, make
from motorsynergy.tasks.energy import energy_and_work, energy_proxy, mechanical_work
from motorsynergy.tasks.registry import ENTRY_POINTS, family_class, split_parameters


def test_importing_the_tasks_changes_no_warning_filter() -> None:
    code = ("import warnings, gymnasium, mujoco, numpy\nbefore = list(warnings.filters)\n"
            "import motorsynergy.tasks\nassert warnings.filters == before, warnings.filters[:3]\n")  # fmt: skip
    src = str(Path(__file__).parents[2] / "src")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={"PYTHONPATH": src})
    assert out.returncode == 0, out.stderr


@pytest.mark.parametrize("family", sorted(ENTRY_POINTS))
def test_families_declare_only_their_own_keywords(family) -> None:
    cls = family_class(family)
    common = set(inspect.signature(BodyEnv.__init__).parameters) - {"self", "task_params"}
    own = set(inspect.signature(cls._setup).parameters) - {"self"}
    assert own and not own & common  # the common keywords are declared once, in BodyEnv
    assert "__init__" not in vars(cls) or family == "ant"  # the ant only picks its task before the body compiles
    assert {"energy_weight", "contact_forces", "frame_skip"} <= set(cls.task_parameters())


def test_make_splits_body_and_task_keywords_once() -> None:
    body, body_params, task_params = split_parameters(
        "run", {"body": "half_cheetah", "joints": ["bthigh"], "mass_scale": 2.0, "energy_weight": 0.5,
                "ctrl_cost_weight": 0.2})  # fmt: skip
    assert body == "half_cheetah"
    assert body_params == {"joints": ["bthigh"], "mass_scale": 2.0}
    assert task_params == {"energy_weight": 0.5, "ctrl_cost_weight": 0.2}
    env = make("HalfCheetah", joints=["bthigh"], mass_scale=2.0, energy_weight=0.5)
    assert env.unwrapped.joint_names == ("bthigh",) and env.unwrapped.energy_weight == 0.5
    with pytest.raises(MotorsynergyError, match="body_params"):
        family_class("run")(joints=["bthigh"])  # direct construction: body keywords go in body_params


@pytest.mark.parametrize(("family", "body", "missing"), [
    ("squat", "long_ant", "a body 'torso' with geoms 'torso' and 'head'"),
    ("track", "half_cheetah", "'fingertip'"),
    ("ant", "half_cheetah", "free joint"),
    ("run", "vertical_arm", "slide along x"),
])  # fmt: skip
def test_a_body_without_what_the_family_needs_is_named(family, body, missing) -> None:
    with pytest.raises(MotorsynergyError, match=missing):
        family_class(family)(body)


def test_envs_report_the_energy_functions_values() -> None:
    env = make("FullCheetahHeavy-SymlossT-v4")
    env.reset(seed=3)
    u = env.unwrapped
    before = u.data.qpos[u._qadr].copy()
    info = env.step(np.linspace(-1.3, 1.3, 12))[4]
    a, dtheta = info["applied_action"], u.data.qpos[u._qadr] - before
    assert (info["energy"], info["energy_work"]) == energy_and_work(a, dtheta, np.abs(u._gear))
    assert info["energy"] == energy_proxy(a, dtheta) and info["energy_work"] == mechanical_work(u._gear, a, dtheta)
