"""fit.py's one loop, once for each of the three tasks (decoder, generator, evaluator) on tiny
models: resuming continues from the saved step to the same weights as an uninterrupted run, a
Ctrl-C (a real SIGINT) saves a checkpoint that resumes, and validation keeps the best checkpoint
by the task's metric in the task's direction. (Data-parallel runs: test_distributed.py.)"""

from __future__ import annotations

import signal

import numpy as np
import pytest
import torch

from como_core.dataset_cache import load_stats
from como_core.models.checkpoint import read_checkpoint, save_checkpoint
from como_core.models.decoder import Decoder, load_decoder
from como_core.models.evaluator import load_evaluator
from como_core.models.generator import load_generator
from como_core.training.fit import fit, start_run, train_and_val
from como_core.training.train_decoder import DecoderTask

from ddp_worker import TASKS, configs, trainer_of, weights_digest

LOADERS = {"decoder": load_decoder, "generator": load_generator, "evaluator": load_evaluator}

pytestmark = pytest.mark.usefixtures("one_thread")


def quiet(line: str) -> None:
    pass


@pytest.fixture(scope="module")
def train(tiny_dataset, cached_minilm, tmp_path_factory):
    """train(task, out, steps, ...) → fit's summary of a tiny run of that task."""
    cache = tmp_path_factory.mktemp("runs")

    def run(task: str, out=None, steps: int = 4, resume: bool = False, echo=quiet,
            val_every: int = 2, log_every: int = 2):
        module, cfg, model_cfg = configs(task, steps, val_every, log_every)
        extra = {} if task == "decoder" else {"encoder": cached_minilm}
        return trainer_of(module, task)(tiny_dataset, out or cache / f"{task}-{steps}", cfg,
                                        model_cfg, resume=resume, progress=False, echo=echo, **extra)
    return run


@pytest.fixture(scope="module")
def straight(train):
    """The weights digest of an uninterrupted 4-step run, per task (computed once)."""
    done: dict[str, str] = {}

    def digest(task: str) -> str:
        if task not in done:
            done[task] = weights_digest(train(task, steps=4)["model"])
        return done[task]
    return digest


@pytest.mark.parametrize("task", TASKS)
def test_resume_continues_to_the_uninterrupted_result(task, train, straight, tmp_path):
    first = train(task, tmp_path, steps=2)
    assert first["step"] == 2 and read_checkpoint(tmp_path / "last")[0]["step"] == 2
    resumed = train(task, tmp_path, steps=4, resume=True)
    assert resumed["step"] == 4
    log = (tmp_path / "train.log").read_text()
    assert f"resumed from {tmp_path / 'last'} at step 2" in log and "val step 4 " in log
    assert weights_digest(resumed["model"]) == straight(task)
    assert weights_digest(LOADERS[task](tmp_path / "last")) == straight(task)


@pytest.fixture
def ctrl_c_raises():
    """SIGINT raises KeyboardInterrupt, as in a terminal (a shell starts background jobs with
    SIGINT ignored, and Python then keeps it ignored)."""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


@pytest.mark.parametrize("task", TASKS)
def test_an_interrupt_saves_a_checkpoint_that_resumes(task, train, straight, tmp_path, ctrl_c_raises):
    def ctrl_c_after_step_3(line: str) -> None:     # the user presses Ctrl-C as step 3 is logged
        if line.startswith("step 3 "):
            signal.raise_signal(signal.SIGINT)

    stopped = train(task, tmp_path, steps=4, echo=ctrl_c_after_step_3, log_every=1)
    assert stopped["step"] == 3
    log = (tmp_path / "train.log").read_text()
    assert f"interrupted at step 3: saved {tmp_path / 'last'}" in log and "step 4 " not in log
    meta = read_checkpoint(tmp_path / "last")[0]
    assert meta["step"] == 3 and meta["kind"] == f"{task}-train" and "optimizer" in meta
    resumed = train(task, tmp_path, steps=4, resume=True)
    assert resumed["step"] == 4
    assert weights_digest(resumed["model"]) == straight(task)


@pytest.mark.parametrize("task", TASKS)
def test_validation_keeps_the_best_by_the_task_metric(task, train, tmp_path):
    module, _, _ = configs(task, 1)
    kind = getattr(module, TASKS[task])
    summary = train(task, tmp_path, steps=4, val_every=1)
    history = summary["history"]
    assert [step for step, _ in history] == [1, 2, 3, 4]
    values = [m[kind.metric] for _, m in history]
    pick = int(np.argmin(values) if kind.lower_is_better else np.argmax(values))
    assert summary["best"]["step"] == history[pick][0]
    best = read_checkpoint(tmp_path / "best")[0]
    assert best["kind"] == task and best["step"] == history[pick][0]
    assert best["best"][kind.metric] == pytest.approx(values[pick])


def test_the_direction_of_the_metric_decides_the_best(tiny_dataset, tmp_path):
    """The same decoder run kept by the highest MPJPE instead: the other end of its history."""
    _, cfg, model_cfg = configs("decoder", 4, val_every=1)
    picks = {}
    for lower in (True, False):
        out = tmp_path / str(lower)
        with start_run(tiny_dataset, out, cfg, False, False, quiet) as (run, cfg):
            windows, val = train_and_val(run)
            torch.manual_seed(cfg.seed)
            model = Decoder(model_cfg)
            model.set_normalization(*load_stats(tiny_dataset))
            task = DecoderTask(cfg, windows, val, run.data_dir, lower_is_better=lower)
            summary = fit(task, model, cfg, run)
        values = [m["mpjpe_mm"] for _, m in summary["history"]]
        assert len(set(values)) == len(values)          # four distinct validations
        expected = np.argmin(values) if lower else np.argmax(values)
        picks[lower] = summary["best"]["step"]
        assert picks[lower] == summary["history"][expected][0]
        assert read_checkpoint(out / "best")[0]["step"] == picks[lower]
    assert picks[True] != picks[False]


def test_a_fine_tune_resumes_in_the_statistics_it_started_with(tiny_dataset, tmp_path):
    """--init brings its own Mean/Std (other data's); a resumed fine-tune keeps normalizing its
    targets with them, so it still ends where the uninterrupted fine-tune does."""
    module, _, model_cfg = configs("decoder", 4)
    mean, std = load_stats(tiny_dataset)
    other = Decoder(model_cfg)
    other.set_normalization(mean + 0.1 * std, 1.5 * std)
    save_checkpoint(tmp_path / "init", other, {"config": other.config_dict()})

    def fine_tune(out, steps, resume=False):
        _, cfg, _ = configs("decoder", steps)
        cfg.init = str(tmp_path / "init")
        return module.train_decoder(tiny_dataset, out, cfg, model_cfg, resume=resume,
                                    progress=False, echo=quiet)

    fine_tune(tmp_path / "a", 2)
    resumed = fine_tune(tmp_path / "a", 4, resume=True)
    straight = fine_tune(tmp_path / "b", 4)
    assert np.allclose(resumed["model"].std.numpy(), 1.5 * std)
    assert weights_digest(resumed["model"]) == weights_digest(straight["model"])
