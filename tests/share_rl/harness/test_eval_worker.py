"""Evaluations in a worker process: the same numbers as in place, errors named, resumes that keep them."""

from __future__ import annotations

import functools

import pytest
from stable_baselines3.common.logger import configure

from share_rl.harness import train
from share_rl.harness.callbacks import PeriodicEval
from share_rl.harness.eval_worker import EvaluationWorker, EvaluationWorkerError
from share_rl.harness.evaluation import evaluate, model_policy
from share_rl_algos.baselines import make_baseline, make_env
from share_rl_algos.common.callbacks import TaskMetricsCallback

EVAL_ENV = functools.partial(make_env, "SHaRe-RL", vision=False, training=False, seed=0, max_episode_steps=5)


def _broken_env():
    raise RuntimeError("no such connector")


def _model():
    env = make_env("SHaRe-RL", vision=False, interventions=False, max_episode_steps=5)
    model = make_baseline("SHaRe-RL", env, buffer_size=100, learning_starts=10, batch_size=8)
    model.set_logger(configure(None, [""]))
    return model


def test_the_worker_scores_a_policy_as_the_training_process_would():
    model = _model()
    expected = evaluate(model_policy(model), EVAL_ENV(), episodes=2, seed=0)
    with EvaluationWorker(EVAL_ENV, episodes=2, seed=0) as worker:
        worker.submit("first", model.policy)
        assert worker.outstanding == ["first"]
        assert worker.wait() == ("first", expected)
        assert worker.outstanding == [] and worker.poll() == []
        with pytest.raises(EvaluationWorkerError, match="no evaluation is outstanding"):
            worker.wait()


def test_a_worker_that_cannot_build_its_env_says_why():
    model = _model()
    with EvaluationWorker(_broken_env, episodes=1, seed=0) as worker:
        # at the first request, or at its answer when the worker has not failed yet
        with pytest.raises(EvaluationWorkerError, match="could not build its evaluation env(.|\n)*no such connector"):
            worker.submit(60, model.policy)
            worker.wait()


def test_an_evaluation_left_outstanding_by_a_checkpoint_is_redone_at_its_step_or_dropped():
    model = _model()
    pending = {"env_steps": 0, "intervention_rate": 0.25, "train_success_rate": None, "train_episodes": 0}
    history: list = []
    evaluator = PeriodicEval("t", EVAL_ENV(), 60, 1, 0, TaskMetricsCallback(), history, 0.0, pending=[pending])
    assert evaluator.pending() == [pending]
    assert evaluator.resubmit(model) == []  # the model is at step 0: evaluated (in place, no worker)
    assert [h["env_steps"] for h in history] == [0] and history[0]["intervention_rate"] == 0.25
    assert evaluator.pending() == []
    stale = PeriodicEval("t", EVAL_ENV(), 60, 1, 0, TaskMetricsCallback(), [], 0.0,
                         pending=[{**pending, "env_steps": 60}])
    assert stale.resubmit(model) == [60] and stale.pending() == []
    with pytest.raises(ValueError, match="needs an eval_env"):
        PeriodicEval("t", None, 60, 1, 0, TaskMetricsCallback(), [], 0.0)


def test_a_run_with_the_eval_worker_records_the_same_evaluations(tmp_path):
    kwargs = dict(seed=0, profile="tiny", threads=1)
    here = train.run("SHaRe-RL_no-vision", root=tmp_path / "here", **kwargs)
    there = train.run("SHaRe-RL_no-vision", root=tmp_path / "there", eval_worker=True, **kwargs)
    timing = ("wall_time_s", "peak_rss_mb")
    strip = lambda curve: [{k: v for k, v in h.items() if k not in timing} for h in curve]  # noqa: E731
    assert [h["env_steps"] for h in there["curve"]] == [60, 120]
    assert strip(there["curve"]) == strip(here["curve"])
    assert there["eval_worker"] and not here["eval_worker"]
    assert there["success_rate"] == here["success_rate"]  # the final evaluation, in place in both
