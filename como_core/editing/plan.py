"""An edit plan: what an instruction changes, as data that every editor path shares.

The offline interpreter and the three-step LLM protocol both answer an instruction with an
``EditPlan``; the GUI, the CLI and the benchmark apply it with ``apply_plan`` (in ops.py) and
show ``describe()`` to the user. Steps are code steps (5 per second), windows are [start, end).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace

from ..skeleton import BODY_PARTS, SMPL22


@dataclass(frozen=True)
class Operation:
    """One edit operation by name with its arguments, e.g. Operation("set_codes", {...}).

    ``name`` is an entry of ops.py's operation table (set_codes, shift_levels, scale_range,
    time_stretch, insert_steps, delete_steps, paste_steps, mirror_window, complete_pose); ``args``
    are its keyword arguments besides the grid.
    """

    name: str
    args: dict


@dataclass(frozen=True)
class JointGoal:
    """A target the codebook cannot state: ``joint`` within ``within`` m of ``target`` (+ offset).

    ``target`` is a canonical joint name (skeleton.py) or a body point of ``BODY_POINTS``; the
    offset is in the body's heading frame (x: the body's left, y: up, z: forward), so "hand
    20 cm in front of the chest" is JointGoal("R_wrist", "spine3", (a, b), 0.08, (0, 0, 0.2)).
    ``swings``: the goal holds only while the source has that leg's foot off the floor, on each
    of its steps ("lift the knee high on every step"): the stances between stay planted
    (splice.py splits it into one goal per swing).
    """

    joint: str
    target: str
    steps: tuple[int, int]                          # code steps [start, end)
    within: float = 0.10                            # meters
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    swings: bool = False                            # only over the source's swings of that leg


@dataclass(frozen=True)
class RootGoal:
    """The root's horizontal speed over a window (stop: max_speed 0.1 and plant_feet)."""

    steps: tuple[int, int]
    max_speed: float | None = None                  # m/s
    min_speed: float | None = None                  # m/s
    plant_feet: bool = False                        # feet on the floor and not sliding


@dataclass(frozen=True)
class MeasureGoal:
    """Move one category's measured quantity past its code (a degree beyond the last level).

    ``direction`` +1 asks for more of the category's measure (a larger angle, distance, offset
    along its axis, tilt from vertical or height), -1 for less, by ``margin`` in the measure's
    units (degrees or meters) beyond what the source shows in the window.
    """

    category: int                                   # codebook category id
    steps: tuple[int, int]
    direction: int                                  # +1 or -1
    margin: float


@dataclass(frozen=True)
class PoseGoal:
    """Body parts play the source: their joints (relative to the pelvis, in the heading frame)
    follow the source's frame by frame, or its pose at one step (``hold_step``), through the
    left/right mirror map when ``mirror`` (the left arm playing what the source's right arm did).

    Substitution and side swaps say this ("use the left hand instead": the left arm plays the
    right arm's motion mirrored, the right arm the left's); "only the right hand" holds the
    other arm at a step of the source where it rests. Codes say it only to their bins' width.
    """

    parts: tuple[str, ...]                          # skeleton.BODY_PARTS
    steps: tuple[int, int]
    mirror: bool = False
    hold_step: int | None = None                    # the source's pose at this code step
    within: float = 0.03                            # meters, per joint


# body points a JointGoal may aim at besides the joints: the torso centre (as in the codebook)
# and the floor below the joint itself
BODY_POINTS = ("torso", "floor")
Goal = JointGoal | RootGoal | MeasureGoal | PoseGoal


# goals as JSON objects (project files, the LLM's answers): {"type": "joint", "joint": ...}
GOAL_TYPES = {"joint": JointGoal, "root": RootGoal, "measure": MeasureGoal, "pose": PoseGoal}
# list fields that hold names, not numbers
NAMED_LISTS = frozenset({"parts"})


def goal_to_json(goal: Goal) -> dict:
    """A goal as a JSON object: its fields and ``type`` (a key of GOAL_TYPES)."""
    kind = next(k for k, cls in GOAL_TYPES.items() if isinstance(goal, cls))
    return {"type": kind, **{k: list(v) if isinstance(v, tuple) else v for k, v in asdict(goal).items()}}


def goal_from_json(data, where: str = "goal") -> Goal:
    """goal_to_json's inverse; a bad object raises ValueError naming ``where`` and the field."""
    if not isinstance(data, dict) or data.get("type") not in GOAL_TYPES:
        raise ValueError(f"{where}: must be an object with 'type' one of {', '.join(GOAL_TYPES)}")
    cls = GOAL_TYPES[data["type"]]
    known = {f.name: f for f in fields(cls)}
    extra = sorted(set(data) - set(known) - {"type"})
    if extra:
        raise ValueError(f"{where}: unknown field {extra[0]!r} for a {data['type']} goal")
    args = {}
    for name, value in data.items():
        if name == "type":
            continue
        if isinstance(value, list) and name in NAMED_LISTS:
            if not all(isinstance(v, str) for v in value):
                raise ValueError(f"{where}: field {name!r} must hold names, got {value!r}")
            value = tuple(value)
        elif isinstance(value, list):
            if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
                raise ValueError(f"{where}: field {name!r} must hold numbers, got {value!r}")
            value = tuple(value)
        args[name] = value
    try:
        goal = cls(**args)
    except TypeError as exc:
        raise ValueError(f"{where}: {exc}") from None
    steps = goal.steps
    if (len(steps) != 2 or not all(isinstance(v, int) for v in steps) or not 0 <= steps[0] < steps[1]):
        raise ValueError(f"{where}: field 'steps' must be [start, end) code steps, got {list(steps)!r}")
    if isinstance(goal, JointGoal):
        for name, value in (("joint", goal.joint), ("target", goal.target)):
            if value not in SMPL22.joints and (name == "joint" or value not in BODY_POINTS):
                raise ValueError(f"{where}: field {name!r}: unknown joint {value!r}")
        if len(goal.offset) != 3:
            raise ValueError(f"{where}: field 'offset' must be [x, y, z] meters")
    if isinstance(goal, PoseGoal):
        bad = [p for p in goal.parts if p not in BODY_PARTS]
        if bad or not goal.parts:
            raise ValueError(f"{where}: field 'parts': unknown body part {bad[0] if bad else None!r}")
        if goal.hold_step is not None and (not isinstance(goal.hold_step, int) or goal.hold_step < 0):
            raise ValueError(f"{where}: field 'hold_step' must be a code step, got {goal.hold_step!r}")
    if isinstance(goal, MeasureGoal) and goal.direction not in (-1, 1):
        raise ValueError(f"{where}: field 'direction' must be 1 or -1, got {goal.direction!r}")
    return goal


def shift_goal(goal: Goal, start: int, end: int) -> Goal:
    """The goal over code steps [start, end) instead."""
    return replace(goal, steps=(int(start), int(end)))


@dataclass(frozen=True)
class EditPlan:
    instruction: str
    window: tuple[int, int]                 # code steps [start, end) the edit is about
    operations: tuple[Operation, ...]       # applied in order
    summary: tuple[str, ...] = ()           # the change in words, one line per operation
    backend: str = "offline"                # "offline" or the LLM model that answered
    goals: tuple[Goal, ...] = ()            # joint-space targets refinement realizes next to the codes
    # the body parts the instruction names (skeleton.BODY_PARTS, plus "trajectory" for the root's
    # path and speed); refinement holds every other part and the trajectory as they were.
    # Empty: not stated (older plans), nothing is held.
    parts: tuple[str, ...] = ()
    transcript: tuple[dict, ...] = field(default=(), compare=False)  # LLM messages, if any

    def describe(self) -> str:
        head = f"{self.instruction!r}: steps {self.window[0]}-{self.window[1]} ({self.backend})"
        return "\n".join([head] + [f"  - {line}" for line in self.summary])


class EditNotUnderstood(ValueError):
    """The instruction could not be turned into a plan; nothing was changed."""
