"""Schema-constrained answers, dialects, the one fallback, goals, the deadline and prompt sizes
of the LLM protocol, against a real loopback server."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
from test_llm_protocol import (
    ELBOW,
    GOOD,
    HAND_UP,
    INSTRUCTION,
    LENGTH,
    NEW_ELBOW,
    NEW_HAND,
    WINDOW,
    N,
    codes,
    make_client,
    random_grid,
)

from como_core.codebook import PAPER_CODEBOOK as CB
from como_core.editing.llm import prompts, schemas
from como_core.editing.llm.client import DIALECTS, LLMTimeout
from como_core.editing.llm.draft import draft_for
from como_core.editing.llm.protocol import plan_with_llm
from como_core.editing.plan import JointGoal, MeasureGoal, PoseGoal, RootGoal
from como_core.paths import SAMPLES

from llm_server import ScriptedLLM, Slow, Status
from support import WAIT_S


@pytest.fixture
def grid():
    return random_grid()

NAMES = [schemas.compact_name(CB.categories[c]) for c in (HAND_UP, ELBOW)]
BY_NAME = [GOOD["frames"], json.dumps({"categories": NAMES, "parts": ["left hand"],
                                       "goals": []}),
           codes(ELBOW, NEW_ELBOW), codes(HAND_UP, NEW_HAND)]


def _fits(value, schema: dict) -> bool:
    """Whether value fits the subset of JSON schema schemas.py writes."""
    if "anyOf" in schema:
        return any(_fits(value, s) for s in schema["anyOf"])
    if "enum" in schema and value not in schema["enum"]:
        return False
    kind = schema.get("type")
    if kind == "object":
        return (isinstance(value, dict) and set(value) == set(schema["required"])
                and all(_fits(value[k], s) for k, s in schema["properties"].items()))
    if kind == "array":
        return isinstance(value, list) and all(_fits(v, schema["items"]) for v in value)
    return True


def _schema_of(body: dict, dialect: str) -> dict | None:
    fmt = body.get("response_format")
    return {"json_schema": lambda: fmt["json_schema"]["schema"],
            "json_object+schema": lambda: fmt["schema"],
            "json_object": lambda: None, "plain": lambda: None}[dialect]()


@pytest.mark.parametrize("dialect", DIALECTS)
def test_each_question_sends_its_schema_in_the_dialect(grid, dialect):
    with ScriptedLLM(BY_NAME) as llm:
        plan = plan_with_llm(INSTRUCTION, grid, make_client(llm.base_url, dialect=dialect))
    assert [op.args["category"] for op in plan.operations] == [ELBOW, HAND_UP]
    assert plan.parts == ("left hand",)
    bodies = llm.bodies()
    assert len(bodies) == 4
    expected_type = {"json_schema": "json_schema", "json_object+schema": "json_object",
                     "json_object": "json_object", "plain": None}[dialect]
    for body, answer in zip(bodies, BY_NAME):
        assert body.get("response_format", {}).get("type") == expected_type
        assert 0 < body["max_tokens"] <= 200                  # a per-question answer length
        schema = _schema_of(body, dialect)
        if schema is not None:
            assert _fits(json.loads(answer), schema)         # the answers the server would give
            text = json.dumps(schema)
            assert not any(k in text for k in ('"minimum"', '"maximum"', '"uniqueItems"'))
    if dialect == "json_schema":
        cats = bodies[1]["response_format"]["json_schema"]
        assert cats["name"] == "categories" and cats["strict"] is True
        offered = cats["schema"]["properties"]["categories"]["items"]["enum"]
        assert set(NAMES) <= set(offered) and len(offered) <= prompts.MAX_OFFERED + 4
        ids = bodies[2]["response_format"]["json_schema"]["schema"]["properties"]["codes"]
        assert ids["items"]["enum"] == [CB.code_id(ELBOW, k) for k in range(18)]
        steps = bodies[0]["response_format"]["json_schema"]["schema"]["properties"]
        assert steps["end"]["enum"] == list(range(1, LENGTH + 1))
        assert bodies[2]["max_tokens"] == prompts.codes_answer_tokens(N)


@pytest.mark.parametrize("status", [400, 422, 500])
def test_a_refused_format_gets_exactly_one_fallback(grid, status):
    with ScriptedLLM([Status(status, message="response_format json_schema not supported")]
                     + BY_NAME) as llm:
        plan = plan_with_llm(INSTRUCTION, grid, make_client(llm.base_url, max_retries=4))
    assert len(plan.operations) == 2
    bodies = llm.bodies()
    assert len(bodies) == 5                               # the refusal, then 4 plain questions
    assert "response_format" in bodies[0] and bodies[1]["messages"] == bodies[0]["messages"]
    assert not any("response_format" in b for b in bodies[1:])


def test_a_500_after_the_format_was_taken_is_a_server_fault(grid):
    waits = []
    with ScriptedLLM([BY_NAME[0], Status(500)] + BY_NAME[1:]) as llm:
        client = make_client(llm.base_url)
        client._sleep = waits.append
        plan_with_llm(INSTRUCTION, grid, client)
    assert waits == [0.01] and all("response_format" in b for b in llm.bodies())


def test_goals_round_trip_into_the_plan(grid):
    goals = [{"kind": "joint", "joint": "L_wrist", "target": "L_hip", "within": 0.08,
              "offset": [0.05, 0, 0]},
             {"kind": "root", "max_speed": 0.1, "min_speed": None, "plant_feet": True},
             {"kind": "measure", "category": NAMES[1], "direction": -1, "margin": 15},
             {"kind": "pose", "parts": ["right arm", "right hand"], "mirror": False, "hold_step": 1,
              "within": 0.03}]
    answer = json.dumps({"categories": [], "parts": ["left hand", "trajectory"],
                         "goals": goals})
    with ScriptedLLM([answer]) as llm:
        plan = plan_with_llm("put the left hand on the hip and stop", grid,
                             make_client(llm.base_url), window=WINDOW)
    assert plan.operations == () and plan.parts == ("left hand", "trajectory")
    assert plan.goals == (JointGoal("L_wrist", "L_hip", WINDOW, 0.08, (0.05, 0.0, 0.0)),
                          RootGoal(WINDOW, 0.1, None, True),
                          MeasureGoal(ELBOW, WINDOW, -1, 15.0),
                          PoseGoal(("right arm", "right hand"), WINDOW, False, 1, 0.03))
    assert any("goal:" in line and "L_hip" in line for line in plan.summary)
    assert schemas.goal_json(plan.goals[0], CB) == goals[0]
    assert schemas.goal_json(plan.goals[3], CB) == goals[3]
    goal_schema = llm.bodies()[0]["response_format"]["json_schema"]["schema"]
    assert _fits(goals[:2] + goals[3:], goal_schema["properties"]["goals"])


BAD_GOALS = {
    "unknown joint": ({"kind": "joint", "joint": "L_hand", "target": "pelvis", "within": 0.1,
                       "offset": [0, 0, 0]}, "joint must be one of"),
    "far too loose": ({"kind": "joint", "joint": "L_wrist", "target": "pelvis", "within": 5,
                       "offset": [0, 0, 0]}, "within = 5 is outside"),
    "short offset": ({"kind": "joint", "joint": "L_wrist", "target": "pelvis", "within": 0.1,
                      "offset": [0, 0]}, "offset must be a list of 3"),
    "speeds crossed": ({"kind": "root", "max_speed": 0.1, "min_speed": 1.0, "plant_feet": False},
                       "min_speed is above max_speed"),
    "no such kind": ({"kind": "teleport"}, "kind"),
    "pose of no part": ({"kind": "pose", "parts": ["tail"], "mirror": True, "hold_step": None,
                         "within": 0.03}, "parts must be a list of"),
    "held past the window": ({"kind": "pose", "parts": ["left arm"], "mirror": False,
                              "hold_step": 999, "within": 0.03}, "hold_step must be null or a step"),
    "margin not a number": ({"kind": "measure", "category": NAMES[1], "direction": 1,
                             "margin": "lots"}, "margin must be a number"),
}


@pytest.mark.parametrize("case", list(BAD_GOALS))
def test_bad_goals_are_reasked(grid, case):
    goal, error = BAD_GOALS[case]
    bad = json.dumps({"categories": [], "parts": [], "goals": [goal]})
    with ScriptedLLM([bad, json.dumps({"categories": NAMES[:1], "parts": [], "goals": []}),
                      codes(HAND_UP, NEW_HAND)]) as llm:
        plan = plan_with_llm(INSTRUCTION, grid, make_client(llm.base_url), window=WINDOW)
    assert plan.goals == () and len(plan.operations) == 1
    reask = llm.bodies()[1]["messages"][-1]["content"]
    assert error in reask, reask


def test_the_deadline_bounds_the_whole_protocol(grid):
    """Every answer comes within the request timeout, but four of them pass the deadline."""
    slow = [Slow(0.6, a) for a in BY_NAME]
    with ScriptedLLM(slow) as llm:
        with pytest.raises(LLMTimeout, match="edit's 1.5 s deadline") as info:
            plan_with_llm(INSTRUCTION, grid, make_client(llm.base_url, timeout=5.0,
                                                         deadline=1.5))
    # cut after some questions were answered: the deadline spans them, not one request
    assert any(m.get("valid") for m in info.value.transcript)
    with ScriptedLLM(slow) as llm:                     # the argument overrides the config
        with pytest.raises(LLMTimeout, match="edit's 0.5 s deadline"):
            plan_with_llm(INSTRUCTION, grid, make_client(llm.base_url), deadline=0.5)


def test_the_parts_question_comes_first_when_nothing_is_named(grid):
    answers = [json.dumps({"parts": ["left hand", "left arm"]}),
               json.dumps({"categories": NAMES[:1], "parts": [], "goals": []}),
               codes(HAND_UP, NEW_HAND)]
    with ScriptedLLM(answers) as llm:
        plan = plan_with_llm("make it purple", grid, make_client(llm.base_url), window=WINDOW)
    assert plan.parts == ("left hand", "left arm")         # from the chosen category
    first = llm.bodies()[0]
    assert first["response_format"]["json_schema"]["name"] == "parts"
    offered = llm.bodies()[1]["response_format"]["json_schema"]["schema"]
    names = offered["properties"]["categories"]["items"]["enum"]
    assert NAMES[0] in names and not any(n.startswith("R-") for n in names)


@pytest.mark.parametrize("text", ["raise the left hand at the end", "bend both knees more",
                                  "put both hands on the hips", "stop and stand still",
                                  "spread the arms wider", "make it purple",
                                  "touch the left knee with the right hand"])
def test_prompts_stay_within_their_token_budget(grid, text):
    """prompts.estimate_tokens counts high (bench_llm_prompts.py: at most ~10 % over
    SmolLM2's tokenizer on these prompts), so this holds the real count to the budget."""
    class Recorder:
        model = "recorder"
        seen: list = []

        def complete(self, messages, *, schema=None, max_tokens=None, deadline=None):
            self.seen.append((schema["title"], "\n".join(m["content"] for m in messages)))
            props = schema["properties"]
            first = {"parts": lambda: {"parts": ["left hand"]},
                     "frames": lambda: {"start": 0, "end": LENGTH},
                     "categories": lambda: {"categories": props["categories"]["items"]["enum"][:3],
                                            "parts": [], "goals": []},
                     "codes": lambda: {"codes": props["codes"]["items"]["enum"][:1] * LENGTH}}
            return json.dumps(first[schema["title"]]())

    rec = Recorder()
    rec.seen = []
    plan_with_llm(text, grid, rec)
    sketch = draft_for(text, grid, None, CB)
    goals = len(sketch.goals) if sketch else 0
    assert {step for step, _ in rec.seen} >= {"frames", "categories", "codes"}
    for step, prompt in rec.seen:
        allowed = prompts.token_budget(step, LENGTH, goals) * prompts.ESTIMATE_SLACK
        assert prompts.estimate_tokens(prompt) <= allowed, (step, prompt)


def test_como_edit_keeps_to_the_deadline(tmp_path, capsys, monkeypatch):
    """`como edit --llm` takes the deadline from the environment: one line, exit 2."""
    from app.cli import main

    for name in ("COMO_LLM_API_KEY", "OPENAI_API_KEY", "COMO_LLM_CONFIG"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "no-config"))
    monkeypatch.setenv("COMO_LLM_DEADLINE", "0.5")
    walk = SAMPLES / "deepmimic_walk.txt"
    with ScriptedLLM([Slow(0.4, a) for a in BY_NAME]) as llm:
        assert main(["edit", str(walk), "raise the left hand", "--dry-run", "--llm",
                     llm.base_url, "--model", "m"]) == 2
    err = capsys.readouterr().err
    assert "edit's 0.5 s deadline" in err and err.count("\n") == 1


def test_the_studio_session_keeps_to_the_deadline():
    """The studio's call path (engine.Session.instruct on its worker) gets the same bound."""
    from como_core.editing.llm.client import LLMConfig
    from engine import Session

    s = Session(threads=1, start_models=False, refine_process=False)
    try:
        s.open(SAMPLES / "deepmimic_walk.txt")
        before = s.state
        with ScriptedLLM([Slow(0.4, a) for a in BY_NAME]) as llm:
            s.llm = LLMConfig(llm.base_url, "m", timeout=5.0, deadline=0.5)
            entry = s.instruct("raise the left hand")
            s.wait(WAIT_S)
        assert entry.status == "failed" and "edit's 0.5 s deadline" in entry.error
        assert s.state is before
    finally:
        s.close()


def test_a_400_about_temperature_keeps_the_format(grid):
    with ScriptedLLM([Status(400, message="Unsupported value: 'temperature'")] + BY_NAME) as llm:
        plan_with_llm(INSTRUCTION, grid, make_client(llm.base_url))
    bodies = llm.bodies()
    assert len(bodies) == 5 and "temperature" in bodies[0]
    assert all("response_format" in b and "temperature" not in b for b in bodies[1:])
    assert "title" not in bodies[1]["response_format"]["json_schema"]["schema"]


def test_the_dialect_setting(tmp_path):
    from como_core.editing.llm.client import LLMConfigError, load_config

    env = {"COMO_LLM_BASE_URL": "http://127.0.0.1:9/v1", "COMO_LLM_MODEL": "m",
           "XDG_CONFIG_HOME": str(tmp_path)}
    assert load_config(env=env).dialect == "json_schema"
    assert load_config(env={**env, "COMO_LLM_DIALECT": "json_object+schema"}).dialect == \
        "json_object+schema"
    with pytest.raises(LLMConfigError, match="COMO_LLM_DIALECT: dialect must be one of"):
        load_config(env={**env, "COMO_LLM_DIALECT": "grammar"})
    toml = tmp_path / "llm.toml"
    toml.write_text('base_url = "http://h:1/v1"\nmodel = "m"\ndialect = "plain"\ndeadline = 9\n')
    cfg = load_config(path=toml, env={})
    assert (cfg.dialect, cfg.deadline) == ("plain", 9)
    toml.write_text('base_url = "http://h:1/v1"\nmodel = "m"\ndialect = "xml"\n')
    with pytest.raises(LLMConfigError, match="llm.toml: dialect must be one of"):
        load_config(path=toml, env={})


def test_a_substitution_draft_carries_its_pose_goals_to_the_model(shared_data):
    """"use the right hand instead": the interpreter's draft holds PoseGoals (the arms swap);
    the categories question shows them as the schema's "pose" goals, and they parse back."""
    from como_core.canonical import resample_positions
    from como_core.codebook import codebook_named
    from como_core.editing.llm.answers import parse_goal
    from como_core.formats import load_motion
    from como_core.motion import CANONICAL_FPS
    from como_core.posecodes import encode

    cb = codebook_named("trajectory")
    motion = load_motion(shared_data / "samples" / "dataset-2_wave-left-hand_normal_001.bvh")
    levels = encode(resample_positions(motion.joints, motion.fps, CANONICAL_FPS), codebook=cb)
    sketch = draft_for("use the right hand instead", levels, None, cb)
    poses = [g for g in sketch.goals if isinstance(g, PoseGoal)]
    assert len(poses) == 2 and all(g.mirror for g in poses)
    prompt = prompts.categories_prompt("use the right hand instead", levels, sketch.window, cb,
                                       list(sketch.categories), 12, sketch)
    said = json.loads(prompt.split("goals: ", 1)[1].split("\n", 1)[0])
    schema = schemas.categories_schema([schemas.compact_name(cb.categories[c])
                                        for c in sketch.categories])
    assert _fits(said, schema["properties"]["goals"])
    back = [parse_goal(g, cb, sketch.window, "goal") for g in said if g["kind"] == "pose"]
    assert back == [replace(g, steps=sketch.window) for g in poses]
