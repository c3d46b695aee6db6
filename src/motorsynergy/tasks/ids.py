"""The id table: every environment id of the reference, as data (id, reward family, paper, keyword arguments,
analysis agent).

One row per id; variants are rows, not subclasses. The keyword arguments are flat (task weights and body
parameters together); :func:`motorsynergy.tasks.make` splits them. :mod:`motorsynergy.tasks.registry`
registers every row in Gymnasium. Where a number comes from: docs/reference.md ('Run task', 'Cheetah bodies',
'FullCheetahHeavy and gaits', 'Vertical arm', '3-D arm', 'Squat task', 'Ant tasks', 'Other reference ids').

To add an id: add a row to the group it belongs to (or a new group function listed in :data:`ID_TABLE`).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any, NamedTuple

__all__ = ["CTRL_VERSIONS", "ENERGY_TAGS", "HC_SUBSETS", "ID_TABLE", "REAL_ARM_VERSIONS", "REAL_FC_SPEEDS",
           "SPEED_VERSIONS", "IdRow", "abbreviate"]


class IdRow(NamedTuple):
    """One row of the table."""

    env_id: str
    family: str
    paper: str
    kwargs: dict[str, Any]
    analysis_agent: str
    """The row of the synergy settings table its runs are analysed with (docs/reference.md, 'Synergy settings
    table'): the reference's abbreviation of the domain (``HC``, ``HC4dof``, ``FCheavy``, ``VA6dof``, ...)."""
    reduced_agent: str | None
    """The agent of this id with a ``joints`` subset of ``n`` joints, a ``{n}`` template (``"HC{n}dof"``);
    ``None``: a joint subset keeps :attr:`analysis_agent`."""


#: Domain prefix -> the reference's abbreviation (docs/reference.md, 'Reference file names'); longest first.
_ABBREVIATIONS = (("HalfCheetahSquat", "HCsquat"), ("HalfCheetahHeavy", "HCheavy"), ("HalfCheetah", "HC"),
                  ("FullCheetahHeavy", "FCheavy"), ("FullCheetah", "FC"))


def abbreviate(domain: str) -> str:
    """The reference analysis abbreviation of a domain (docs/reference.md, 'Reference file names').

    >>> [abbreviate(d) for d in ("HalfCheetah", "HalfCheetahHeavy", "HalfCheetah4dof",
    ...                          "HalfCheetahSquat2dof", "FullCheetahHeavy", "VA6dof", "AntRun")]
    ['HC', 'HCheavy', 'HC4dof', 'HCsquat2dof', 'FCheavy', 'VA6dof', 'AntRun']
    """
    for long, short in _ABBREVIATIONS:
        if domain.startswith(long):
            return short + domain[len(long) :]
    return domain


def _row(env_id: str, family: str, paper: str = "", **kwargs: Any) -> IdRow:
    """A row; the analysis agent is the domain's abbreviation, and a HalfCheetah body's joint subsets take the
    reference's reduced-cheetah agents (``HC<n>dof`` running, ``HCsquat<n>dof`` squatting)."""
    reduced = None
    if kwargs.get("body") == "half_cheetah":
        reduced = "HCsquat{n}dof" if family == "squat" else "HC{n}dof"
    return IdRow(env_id, family, paper, kwargs, abbreviate(env_id.split("-", 1)[0]), reduced)


# ------------------------------------------------------------------------------ Paper 1 and HalfCheetah subsets
_HC = {"body": "half_cheetah", "forward_reward_weight": 1.0, "ctrl_cost_weight": 0.1}
#: Energy-weight tags of the reference task names.
ENERGY_TAGS = {"Energy0": 0.0, "EnergyPoint1": 0.1, "EnergyPoint5": 0.5, "EnergyOne": 1.0, "EnergyOnePoint5": 1.5,
               "EnergyTwo": 2.0, "EnergyFour": 4.0, "EnergySix": 6.0}  # fmt: skip
#: Joint subsets of the reduced HalfCheetah domains; False: the model loses the front foot (4dof and 2dof).
HC_SUBSETS: dict[str, tuple[tuple[str, ...], bool]] = {
    "HalfCheetah5dof": (("bthigh", "bshin", "bfoot", "fthigh", "fshin"), True),
    "HalfCheetah5dofv2": (("bthigh", "bshin", "bfoot", "fthigh", "ffoot"), True),
    "HalfCheetah5dofv3": (("bthigh", "bshin", "bfoot", "fshin", "ffoot"), True),
    "HalfCheetah5dofv4": (("bshin", "bfoot", "fthigh", "fshin", "ffoot"), True),
    "HalfCheetah5dofv5": (("bthigh", "bfoot", "fthigh", "fshin", "ffoot"), True),
    "HalfCheetah5dofv6": (("bthigh", "bshin", "fthigh", "fshin", "ffoot"), True),
    "HalfCheetah4dof": (("bthigh", "bshin", "fthigh", "fshin"), False),
    "HalfCheetah4dofv2": (("bshin", "bfoot", "fthigh", "ffoot"), True),
    "HalfCheetah4dofv3": (("bshin", "bfoot", "fshin", "ffoot"), True),
    "HalfCheetah4dofv4": (("bshin", "bfoot", "fthigh", "fshin"), True),
    "HalfCheetah4dofv5": (("bthigh", "bfoot", "fshin", "ffoot"), True),
    "HalfCheetah4dofv6": (("bthigh", "bshin", "fshin", "ffoot"), True),
    "HalfCheetah3doff": (("bthigh", "fthigh", "fshin"), True),
    "HalfCheetah3dofb": (("bthigh", "bshin", "fthigh"), True),
    "HalfCheetah3dofv3": (("bshin", "bfoot", "fthigh"), True),
    "HalfCheetah3dofv4": (("bthigh", "fshin", "ffoot"), True),
    "HalfCheetah2dof": (("bthigh", "fthigh"), False),
    "HalfCheetah2dofv2": (("bfoot", "ffoot"), True),
    "HalfCheetah2dofv3": (("bshin", "fshin"), True),
    "HalfCheetah2dofv4": (("bshin", "fthigh"), True),
    "HalfCheetah2dofv5": (("bthigh", "fshin"), True),
}
#: The reduced domains that also have EnergyOne and Energyz tasks.
_WITH_EXTRA_TASKS = ("HalfCheetah5dof", "HalfCheetah4dof", "HalfCheetah3doff", "HalfCheetah3dofb",
                     "HalfCheetah2dof")


def _paper1() -> Iterator[IdRow]:
    for tag, weight in ENERGY_TAGS.items():
        yield _row(f"HalfCheetah-{tag}-v0", "run", "P1" if weight == 0 else "", **_HC, energy_weight=weight)
    yield _row("HalfCheetah-Energyz-v0", "run", **(_HC | {"ctrl_cost_weight": 0.0}))
    yield _row("HalfCheetah-Energy0-v1", "run", **_HC, model="v2")  # the reference's second model file
    yield _row("HalfCheetahHeavy-Energy0-v0", "run", "P1", **_HC, total_mass=28.0)
    yield _row("FullCheetah-Energy0-v0", "run", "P1", **(_HC | {"body": "full_cheetah"}))


def _hc_subsets() -> Iterator[IdRow]:
    for domain, (joints, ffoot) in HC_SUBSETS.items():
        kw = _HC | {"joints": list(joints)} | ({} if ffoot else {"front_foot": False})
        yield _row(f"{domain}-Energy0-v0", "run", "P2" if domain in ("HalfCheetah4dof", "HalfCheetah2dof") else "",
                   **kw)  # fmt: skip
        if domain in _WITH_EXTRA_TASKS:
            yield _row(f"{domain}-EnergyOne-v0", "run", **kw, energy_weight=1.0)
            yield _row(f"{domain}-Energyz-v0", "run", **(kw | {"ctrl_cost_weight": 0.0}))


# ------------------------------------------------------------------------------------------------ Paper 3
_FCH = _HC | {"body": "full_cheetah", "heavy": True}
#: Version -> target speed v* (m/s) of the FullCheetahHeavy Energy0/Symloss/Spring tasks; v0: none.
SPEED_VERSIONS = {0: 0.0, 1: 0.5, 2: 1.0, 3: 2.0, 4: 3.0, 5: 4.0, 6: 5.0}
#: Version suffix -> (v*, ctrl cost weight) of the Energy0 and Spring tasks: a trailing "5" is ctrl 0.25, "10"
#: ctrl 1, "00" ctrl 0 (docs/reference.md, 'FullCheetahHeavy and gaits').
CTRL_VERSIONS = {"00": (0.0, 0.0), "25": (1.0, 0.25), "210": (1.0, 1.0), "45": (3.0, 0.25), "410": (3.0, 1.0),
                 "65": (5.0, 0.25), "610": (5.0, 1.0)}  # fmt: skip
#: Spring task name -> (damping preset of :func:`motorsynergy.bodies.full_cheetah`, its registered versions
#: without gait, with "G"/"T" gait).
_SPRINGS = {
    "LessSpring": ("heavyv4", ("0", "2", "4", "6"), ()),
    "MoreSpring": ("heavyv5", ("0", "2", "4", "6"), ()),
    "MinSpring": ("heavyv6", ("0", "00", "2", "25", "4", "45", "6", "65"), ("0", "2", "4", "6")),
    "ExSpring": ("heavyv7", ("0", "00", "2", "25", "210", "4", "45", "410", "6", "65", "610"),
                 ("0", "2", "4", "6")),
}
_ENERGY0_VERSIONS = ("0", "00", "1", "2", "25", "3", "4", "45", "5", "6", "65")
#: Contact cost weight of the *Gc* tasks; with it the gallop coupling is skipped (the reference's condition).
_GC_CONTACT = 8e-4
#: Phase delay (steps) of the *Gphase* tasks.
_PHASE_DELAY = 15
#: SymPen versions: (gait, penalty weight, target, v*).
_SYMPEN = {("G", 0): (0.05, 0.0, 3.0), ("G", 1): (0.05, 0.0, 5.0), ("G", 2): (1.0, 2.0, 3.0),
           ("G", 3): (1.0, 2.5, 3.0), ("G", 4): (1.0, 3.0, 3.0), ("G", 5): (1.0, 2.0, 5.0),
           ("G", 6): (1.0, 2.5, 5.0), ("G", 7): (1.0, 3.0, 5.0), ("T", 0): (0.05, 0.0, 3.0),
           ("T", 1): (0.05, 0.0, 5.0)}  # fmt: skip
#: RealFC versions -> v* (m/s): the reference's scaled speeds (its comment: 0.25 stands for 5 m/s).
REAL_FC_SPEEDS = {1: 0.25, 2: 0.5, 3: 0.75, 4: 1.0, 5: 1.25, 6: 1.5}
_GAIT = {"G": "gallop", "T": "trot"}


def _speed_ctrl(version: str) -> dict[str, float]:
    """Keyword arguments of a version suffix of the Energy0/Spring tasks: v* and, where it differs, w_c."""
    speed, ctrl = CTRL_VERSIONS[version] if version in CTRL_VERSIONS else (SPEED_VERSIONS[int(version)], 0.1)
    return {"target_speed": speed} | ({"ctrl_cost_weight": ctrl} if ctrl != 0.1 else {})


def _paper3() -> Iterator[IdRow]:
    fch = "FullCheetahHeavy"
    for v, speed in SPEED_VERSIONS.items():
        paper = "P3" if v in (4, 6) else ""
        yield _row(f"{fch}-Energy0-v{v}", "run", "P3" if v == 4 else "", **_FCH, target_speed=speed)
        yield _row(f"{fch}-SymlossG-v{v}", "run", paper, **_FCH, target_speed=speed, gait="gallop")
        yield _row(f"{fch}-SymlossT-v{v}", "run", paper, **_FCH, target_speed=speed, gait="trot")
    for version in _ENERGY0_VERSIONS:
        if version not in ("0", "1", "2", "3", "4", "5", "6"):
            yield _row(f"{fch}-Energy0-v{version}", "run", **(_FCH | _speed_ctrl(version)))
    for v, speed in ((7, 3.0), (8, 5.0)):  # diagonal trot
        yield _row(f"{fch}-SymlossT-v{v}", "run", **_FCH, target_speed=speed, gait="trotv2")
    yield _row(f"{fch}-SymlossGfblr-v0", "run", **_FCH)  # "gallopFBLR": no coupling in the reference
    for name, (preset, plain, gaited) in _SPRINGS.items():
        body = _FCH | {"damping_preset": preset}
        for version in plain:
            yield _row(f"{fch}-{name}-v{version}", "run", **(body | _speed_ctrl(version)))
        for g, gait in _GAIT.items():
            for version in gaited:
                paper = "P3" if version == "4" and g == "G" else ""
                yield _row(f"{fch}-{name}{g}-v{version}", "run", paper, **body, **_speed_ctrl(version), gait=gait)
    for v in ("21", "41", "61"):  # registered without parameters: the class defaults, i.e. the P1 FullCheetah
        yield _row(f"{fch}-ExSpring-v{v}", "run", **(_HC | {"body": "full_cheetah"}))
    for name, preset in (("Symloss", "heavyv3"), ("MinSpring", "heavyv6"), ("ExSpring", "heavyv7")):
        body = _FCH | {"damping_preset": preset}
        for version in ("0", "2", "4", "6"):
            yield _row(f"{fch}-{name}Gc-v{version}", "run", **body, **_speed_ctrl(version), gait="gallop",
                       contact_cost_weight=_GC_CONTACT)  # fmt: skip
    for name, preset, versions in (("Symloss", "heavyv3", ("0", "4")), ("MinSpring", "heavyv6", ("4",)),
                                   ("ExSpring", "heavyv7", ("4",))):  # fmt: skip
        for version in versions:
            yield _row(f"{fch}-{name}Gphase-v{version}", "run", **(_FCH | {"damping_preset": preset}),
                       **_speed_ctrl(version), gait="gallop", phase_delay=_PHASE_DELAY)  # fmt: skip
    for (g, v), (weight, target, speed) in _SYMPEN.items():
        yield _row(f"{fch}-SymPen{g}-v{v}", "run", **_FCH, target_speed=speed, gait=_GAIT[g],
                   soft_gait_penalty_weight=weight, soft_gait_target=target)  # fmt: skip
    real = _FCH | {"real": True, "forward_reward_weight": 5.0}
    for task, gait in (("RealFC", None), ("RealFCT", "trot"), ("RealFCG", "gallop")):
        for v, speed in REAL_FC_SPEEDS.items():
            kw = real | {"target_speed": speed} | ({"gait": gait} if gait else {})
            if task == "RealFCT" and v == 1:
                kw |= {"forward_reward_weight": 10.0, "ctrl_cost_weight": 0.0}
            yield _row(f"{fch}-{task}-v{v}", "run", **kw)


# ----------------------------------------------------------------------------------------- Paper 2 arms
_VA_CTRL = {"Energy0": 0.05, "Energyz": 0.0, "EnergyPoint5": 0.5, "EnergyOne": 1.0}
_RA = {"body": "real_arm", "distance_reward_weight": 5.0, "shoulder_cost_weight": 1.0, "wrist_cost_weight": 0.0}
#: RealArm versions: v -> (pcx, gear, limb mass scale).
REAL_ARM_VERSIONS = {0: (0.05, 100.0, 1.0), 1: (0.01, 100.0, 1.0), 2: (0.10, 100.0, 1.0), 9: (0.15, 100.0, 1.0),
                     3: (0.20, 100.0, 1.0), 4: (0.05, 50.0, 1.0), 5: (0.05, 25.0, 1.0), 6: (0.05, 25.0, 2.0),
                     7: (0.05, 25.0, 1.5), 8: (0.05, 25.0, 2.5)}  # fmt: skip


def _arms() -> Iterator[IdRow]:
    for n, domain in ((2, "VA"), (4, "VA4dof"), (6, "VA6dof"), (8, "VA8dof")):
        va = {"body": "vertical_arm", "n_joints": n, "distance_reward_weight": 5.0}
        for tag, c in _VA_CTRL.items():
            yield _row(f"{domain}-{tag}-v0", "track", "P2" if tag == "Energy0" else "", **va, ctrl_cost_weight=c)
        yield _row(f"{domain}-smallRange-v0", "track", **va, ctrl_cost_weight=0.05, ranges="small")
        yield _row(f"{domain}-bigRange-v0", "track", **va, ctrl_cost_weight=0.05, ranges="big")
    for n in (3, 4, 5, 6, 7):
        for v, (pcx, gear, mass) in REAL_ARM_VERSIONS.items():
            if n != 7 and v not in (0, 1, 2):
                continue
            kw = _RA | {"n_joints": n, "pcx": pcx}
            kw |= {"gear": gear} if gear != 100.0 else {}
            kw |= {"limb_mass_scale": mass} if mass != 1.0 else {}
            paper = "P2" if v in (0, 1, 2, 3, 4, 5, 9) and (n == 7 or v == 0) else ""
            yield _row(f"RealArm{n}dof-Energy0-v{v}", "track", paper, **kw)
    for n in (4, 5):
        yield _row(f"RealArm{n}dofLT-Energy0-v0", "track", **_RA, n_joints=n, pcx=0.05, gear=60.0)
        yield _row(f"RealArm{n}dofMinE-Energy0-v0", "track", **_RA, n_joints=n, pcx=0.05, min_effort_weight=0.5)


# --------------------------------------------------------------------------------------- Paper 2 squats
_SQ_BODY: dict[int, dict[str, Any]] = {
    2: {"joints": ["bshin", "fshin"]},  # stock geometry, bthigh/bfoot/fthigh/ffoot welded at 0
    4: {"joints": ["bthigh", "bshin", "fthigh", "fshin"], "front_foot": False},  # = HalfCheetah4dof
    6: {},
}
_SQ_CTRL = {2: 0.1, 4: 0.25, 6: 0.25}


def _squats() -> Iterator[IdRow]:
    for n, body in _SQ_BODY.items():
        sq = {"body": "half_cheetah", **body, "distance_reward_weight": 5.0, "horizontal_penalty_weight": 0.1}
        dom = f"HalfCheetahSquat{n}dof"
        yield _row(f"{dom}-EnergyAlt-v0", "squat", "P2", **sq, ctrl_cost_weight=0.0, energy_weight=1.5)
        yield _row(f"{dom}-Energy0-v0", "squat", **sq, ctrl_cost_weight=_SQ_CTRL[n])
        yield _row(f"{dom}-Energyz-v0", "squat", **sq, ctrl_cost_weight=0.0)
        yield _row(f"{dom}-EnergyPoint25-v0", "squat", **sq, ctrl_cost_weight=0.25)
        if n != 2:
            yield _row(f"{dom}-EnergyPoint1-v0", "squat", **sq, ctrl_cost_weight=0.1)


# ----------------------------------------------------------------------------------------- Paper 2 ants
def _ants() -> Iterator[IdRow]:
    yield _row("AntRun-Energy0-v0", "ant", "P2", body="long_ant", task="run")
    yield _row("AntSquaT-Energy0-v0", "ant", "P2", body="long_ant", task="squat", distance_reward_weight=5.0,
               ctrl_cost_weight=0.1, horizontal_penalty_weight=1.0, contact_cost_weight=0.005,
               target_heights=[1.2, 0.3], healthy_z_range=[0.26, 2.0])  # fmt: skip
    yield _row("AntSquaTRedundant-Energy0-v0", "ant", "P2", body="long_ant", redundant=True, task="squat",
               distance_reward_weight=10.0, ctrl_cost_weight=0.1, horizontal_penalty_weight=10.0,
               contact_cost_weight=0.1, target_heights=[1.3, 0.3], healthy_z_range=[0.2, 2.0])  # fmt: skip


# ------------------------------------------------------------- gym-v3 walkers (registered, never in a paper)
#: The reference registered these tags without task-table entries, so each ran with energy weight 0.
_WALKER_TAGS = ("Energy0", "EnergyPoint5", "EnergyOne", "EnergyOnePoint5", "EnergyTwo", "EnergyFour", "EnergySix")
_ANT_TAGS = ("Energy0", "EnergyPoint5", "EnergyOne", "EnergyOnePoint5", "EnergyTwo")
_HUMANOID_TAGS = ("Energy0", "EnergyOne", "EnergyPoint5", "EnergyPoint1", "EnergyPz5")
_WALKER = {"body": "walker2d", "frame_skip": 4, "forward_reward_weight": 1.0, "ctrl_cost_weight": 1e-3,
           "healthy_reward": 1.0, "healthy_z_range": [0.8, 2.0], "healthy_angle_range": [-1.0, 1.0],
           "observation": "planar", "reset_velocity": "uniform", "reset_noise_scale": 5e-3}  # fmt: skip
_ANT_V3 = {"body": "ant", "frame_skip": 5, "forward_reward_weight": 1.0, "ctrl_cost_weight": 0.5,
           "contact_cost_weight": 5e-4, "healthy_reward": 1.0, "healthy_z_range": [0.2, 1.0],
           "observation": "contact", "reset_velocity": "normal", "reset_noise_scale": 0.1}  # fmt: skip
#: Humanoid: the reference's ctrl weight 0.1 on motor commands in [-0.4, 0.4] is 0.1·0.4² on the policy's [-1, 1]
#: (the body rescales the motors, :func:`motorsynergy.bodies.humanoid`).
_HUMANOID = {"body": "humanoid", "frame_skip": 5, "forward_reward_weight": 0.25, "ctrl_cost_weight": 0.1 * 0.4**2,
             "contact_cost_weight": 5e-7, "contact_force_clip": None, "contact_cost_max": 10.0,
             "healthy_reward": 5.0, "healthy_z_range": [1.0, 2.0], "observation": "humanoid",
             "velocity": "mass_center", "reset_velocity": "uniform", "reset_noise_scale": 1e-2}  # fmt: skip


def _walkers() -> Iterator[IdRow]:
    for tag in _WALKER_TAGS:
        yield _row(f"Walker2d-{tag}-v0", "locomotion", **_WALKER)
    for tag in _ANT_TAGS:
        yield _row(f"Ant-{tag}-v0", "locomotion", **_ANT_V3)
    yield _row("AntHeavy-Energy0-v0", "locomotion", **_ANT_V3, total_mass=30.0)
    for tag in _HUMANOID_TAGS:
        yield _row(f"Humanoid-{tag}-v0", "locomotion", **_HUMANOID)


#: Every row, in registration order (the first row of a domain is its base id for :func:`tasks.make`).
ID_TABLE: tuple[IdRow, ...] = (*_paper1(), *_hc_subsets(), *_paper3(), *_arms(), *_squats(), *_ants(),
                               *_walkers())
