"""The JSON schema of each question's answer, sent as the request's ``response_format``.

Servers that constrain decoding to a schema (llama.cpp's grammars, vLLM, Ollama, OpenAI's strict
mode) then produce only well-formed answers with valid names and ids. Written for the common
subset they all take: ``enum`` for every closed set (category names, code ids, step numbers,
joints, parts), objects with all keys required and no others, ``anyOf`` for the goal kinds; no
``minimum``/``maximum``/``uniqueItems``/``minItems`` (several servers reject or ignore them), so
ranges, lengths and duplicates are checked by protocol.py's parsers, which every answer goes
through whatever the server did with the schema.
"""

from __future__ import annotations

from ...codebook import TRAJECTORY_TYPES, Category
from ...skeleton import BODY_PARTS, SMPL22
from ..plan import BODY_POINTS, Goal, JointGoal, MeasureGoal, PoseGoal, RootGoal

PARTS = BODY_PARTS + ("trajectory",)    # EditPlan.parts: the body parts, and the root's path
JOINTS = SMPL22.joints
TARGETS = JOINTS + BODY_POINTS
MAX_ENUM_STEPS = 512                    # longer grids get a plain integer (checked on parse)


# the short words a category's threshold type adds to its name in the categories question
_TYPE_WORDS = {"angle": "bend", "distance": "distance", "relpos_x": "left/right",
               "relpos_y": "up/down", "relpos_z": "front/back", "orientation": "tilt",
               "ground": "ground contact", "root_forward": "forward speed",
               "root_lateral": "sideways speed", "root_turn": "turn rate",
               "root_vertical": "vertical speed"}


def compact_name(cat: Category) -> str:
    """"L-hand vs L-shoulder up/down": the category's joints and its measure, short."""
    return f"{cat.name} {_TYPE_WORDS.get(cat.type.name, cat.type.name)}"


def category_parts(cat: Category) -> tuple[str, ...]:
    """The parts (schemas.PARTS) a category speaks for; the root's motion is "trajectory"."""
    return ("trajectory",) if cat.type.name in TRAJECTORY_TYPES else cat.body_parts


def _object(title: str | None = None, **properties) -> dict:
    out = {"type": "object", "properties": properties, "required": list(properties),
           "additionalProperties": False}
    return {"title": title, **out} if title else out


def _list(items: dict) -> dict:
    return {"type": "array", "items": items}


def _number(nullable: bool = False) -> dict:
    return {"type": ["number", "null"]} if nullable else {"type": "number"}


def _step(values: range) -> dict:
    if len(values) > MAX_ENUM_STEPS:
        return {"type": "integer"}
    return {"type": "integer", "enum": list(values)}


def parts_schema() -> dict:
    """{"parts": [part, ...]}."""
    return _object("parts", parts=_list({"type": "string", "enum": list(PARTS)}))


def frames_schema(length: int) -> dict:
    """{"start": S, "end": E}, S in 0..length-1, E in 1..length."""
    return _object("frames", start=_step(range(length)), end=_step(range(1, length + 1)))


GOAL_KINDS = {"joint": JointGoal, "root": RootGoal, "measure": MeasureGoal, "pose": PoseGoal}


def goal_json(goal: Goal, codebook) -> dict:
    """A plan's goal as an answer states it (the inverse of protocol.parse_goal): no steps,
    since a goal holds over the edit's window, nor a joint goal's ``swings`` (the answers
    cannot say it: a lift on every step is the offline interpreter's reading); a measure names
    its category."""
    kind = next(k for k, cls in GOAL_KINDS.items() if isinstance(goal, cls))
    fields = {k: v for k, v in vars(goal).items() if k not in ("steps", "swings")}
    if isinstance(goal, MeasureGoal):
        fields["category"] = compact_name(codebook.categories[goal.category])
    if "offset" in fields:
        fields["offset"] = [_short(v) for v in fields["offset"]]
    if isinstance(goal, PoseGoal):
        fields["parts"] = list(goal.parts)
    return {"kind": kind, **{k: _short(v) for k, v in fields.items()}}


def _short(value):
    """0.0 → 0, 0.1200000001 → 0.12: numbers as a person (and a tokenizer) would like them."""
    if isinstance(value, float):
        return int(value) if value.is_integer() else round(value, 3)
    return value


def goal_schemas(category_names: list[str]) -> dict:
    """One goal of plan.py's four kinds, told apart by "kind"; steps come from the window (a
    pose's ``hold_step`` is a step of the source: checked on parse)."""
    return {"anyOf": [
        _object(kind={"type": "string", "enum": ["joint"]},
                joint={"type": "string", "enum": list(JOINTS)},
                target={"type": "string", "enum": list(TARGETS)},
                within=_number(), offset=_list(_number())),
        _object(kind={"type": "string", "enum": ["root"]},
                max_speed=_number(nullable=True), min_speed=_number(nullable=True),
                plant_feet={"type": "boolean"}),
        _object(kind={"type": "string", "enum": ["measure"]},
                category={"type": "string", "enum": list(category_names)},
                direction={"type": "integer", "enum": [1, -1]}, margin=_number()),
        _object(kind={"type": "string", "enum": ["pose"]},
                parts=_list({"type": "string", "enum": list(BODY_PARTS)}),
                mirror={"type": "boolean"}, hold_step={"type": ["integer", "null"]},
                within=_number()),
    ]}


def categories_schema(offered: list[str]) -> dict:
    """{"categories": [name, ...], "parts": [part, ...], "goals": [goal, ...]}."""
    return _object("categories",
                   categories=_list({"type": "string", "enum": list(offered)}),
                   parts=_list({"type": "string", "enum": list(PARTS)}),
                   goals=_list(goal_schemas(offered)))


def codes_schema(first_code: int, size: int) -> dict:
    """{"codes": [id, ...]} with ids of one category (the length is checked on parse)."""
    return _object("codes", codes=_list({"type": "integer",
                                         "enum": list(range(first_code, first_code + size))}))


def keywords_schema(parts: tuple[str, ...]) -> dict:
    """{"<part>": "<phrase>", ...}: every part a key, "" for the parts the text says nothing of."""
    return _object("keywords", **{p: {"type": "string"} for p in parts})
