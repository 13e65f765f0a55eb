"""benchmarks/bench_local_llm.py without llama-cpp-python: the server's lifecycle with a real
process on loopback, the case subset, and one benchmark case planned over real HTTP by the
scripted loopback server (tests/llm_server.py), as the local-model run does it."""

from __future__ import annotations

import argparse
import json
import re
import socket
import sys
import urllib.request

import pytest

from benchmarks.bench_local_llm import (
    DIALECT,
    free_port,
    main,
    plan_summary,
    question_summary,
    run_cases,
    serving,
    subset,
)
from benchmarks.edits.cases import load_cases
from como_core.paths import shared_data

from llm_server import ScriptedLLM

needs_shared = pytest.mark.skipif(shared_data() is None, reason="needs the shared data (Bandai archives)")


def test_serving_waits_for_the_server_and_stops_it(tmp_path):
    (tmp_path / "v1").mkdir()
    (tmp_path / "v1" / "models").write_text('{"data": []}')
    port = free_port()
    command = [sys.executable, "-m", "http.server", str(port), "--bind", "127.0.0.1",
               "--directory", str(tmp_path)]
    with serving(command, port, start_timeout=60) as server:
        assert server.url == f"http://127.0.0.1:{port}/v1" and server.died() is None
        with urllib.request.urlopen(f"{server.url}/models", timeout=10) as reply:
            assert json.load(reply) == {"data": []}
        first = server.process
        server.restart()                             # a fresh process on the same port
        assert first.poll() is not None and server.died() is None
        with urllib.request.urlopen(f"{server.url}/models", timeout=10) as reply:
            assert reply.status == 200
        server.process.terminate()                   # a crash mid-run is told, with the log
        server.process.wait(timeout=30)
        assert "the server exited" in server.died()
    with pytest.raises(ConnectionRefusedError), socket.create_connection(("127.0.0.1", port), 5):
        pass                                         # stopped: nothing listens there any more


def test_a_server_that_dies_is_reported_with_its_log():
    command = [sys.executable, "-c", "import sys; print('no such model file'); sys.exit(3)"]
    with pytest.raises(SystemExit, match=r"exited \(3\)[\s\S]*no such model file"):
        with serving(command, free_port(), start_timeout=60):
            pass


def test_subset_takes_the_first_phrasings_of_every_kind():
    dev = load_cases("dev")
    one, two = subset(dev, 1), subset(dev, 2)
    kinds = {c["kind"] for c in dev}
    assert sorted(c["kind"] for c in one) == sorted(kinds)
    assert len(two) == 2 * len(kinds) and len({c["phrasing"] for c in two}) == len(two)
    assert subset(dev, 0) == dev


def test_a_missing_server_python_exits_2(tmp_path, capsys):
    assert main(["--server-python", str(tmp_path / "no-python")]) == 2
    assert "llama-cpp-python is not installed" in capsys.readouterr().err


def _answer(body: dict) -> str:
    """A valid answer to whichever question the request asks, read off its schema."""
    schema = body["response_format"]["schema"]["properties"]
    if "codes" in schema:
        n = int(re.search(r"exactly (\d+) ids", body["messages"][-1]["content"]).group(1))
        return json.dumps({"codes": schema["codes"]["items"]["enum"][-1:] * n})
    if "start" in schema:
        return json.dumps({"start": 0, "end": schema["end"]["enum"][-1]})
    if "categories" in schema:
        return json.dumps({"categories": schema["categories"]["items"]["enum"][:1],
                           "parts": [], "goals": []})
    return json.dumps({"parts": schema["parts"]["items"]["enum"][:1]})


@needs_shared
def test_a_case_is_planned_once_over_http_with_the_servers_dialect(monkeypatch):
    monkeypatch.setenv("COMO_LLM_DIALECT", DIALECT)
    case = next(c for c in load_cases("dev") if c["id"] == "dev-raise_lower-01-0")
    with ScriptedLLM([_answer] * 20) as llm:
        args = argparse.Namespace(split="dev", model=llm.model)
        records, answers = run_cases(llm.base_url, args, [case])
    (rec,) = records
    assert rec["outcome"] in ("pass", "fail") and rec["ms_plan"] > 0
    bodies = llm.bodies()
    # one asking per question: the draft and the refined motion share the plan
    prompts = [b["messages"][-1]["content"] for b in bodies]
    assert len(bodies) == len(set(prompts)) == len(answers) >= 2
    assert all(b["response_format"]["type"] == "json_object" and "schema" in b["response_format"]
               for b in bodies)
    plans = plan_summary(records)
    assert plans["all"] == {**plans[case["kind"]]} and plans["all"]["valid"] == 1
    assert plans["all"]["distinct"] == 1
    questions = question_summary(answers)
    assert {"frames", "categories", "codes"} <= set(questions)
    assert all(q["prompt_median"] == 1 for q in questions.values())   # the scripted server's usage
