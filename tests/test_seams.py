"""Inference never imports training: a fresh interpreter imports every module of the models,
generation, editing and the keyword states, loads the embedded models (their checkpoints), and
still holds no module of ``como_core.training``."""

from __future__ import annotations

import json
import subprocess
import sys

from support import WAIT_S

PROBE = """
import importlib, json, pkgutil, sys
import como_core.editing, como_core.generation, como_core.keyword_states, como_core.models
from como_core import paths
for package in (como_core.models, como_core.editing):
    for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
        importlib.import_module(info.name)
from como_core.models.decoder import load_decoder
from como_core.models.evaluator import load_evaluator
from como_core.models.generator import load_generator
load_decoder(paths.MODELS / "decoder"), load_generator(paths.MODELS / "generator")
load_evaluator(paths.EVALUATOR)
print(json.dumps({"training": sorted(m for m in sys.modules if m.startswith("como_core.training")),
                  "editing": sorted(m for m in sys.modules if m.startswith("como_core.editing."))}))
"""


def test_inference_imports_no_training_module():
    run = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                         timeout=WAIT_S)
    assert run.returncode == 0, run.stderr
    seen = json.loads(run.stdout.splitlines()[-1])
    assert len(seen["editing"]) > 20                 # the walk did import the editor's modules
    assert seen["training"] == []
