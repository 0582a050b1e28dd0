"""Evaluations in a worker process: the same numbers as in place, errors named, resumes that keep them."""

from __future__ import annotations

import functools

import pytest
import torch as th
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


def test_a_ctrl_c_to_the_process_group_leaves_the_worker_to_the_training_process():
    import os
    import signal

    model = _model()
    with EvaluationWorker(EVAL_ENV, episodes=1, seed=0) as worker:
        worker.submit(0, model.policy)
        first = worker.wait()  # serving now
        os.kill(worker._process.pid, signal.SIGINT)
        os.kill(worker._process.pid, signal.SIGTERM)
        worker.submit(1, model.policy)
        assert worker.wait() == (1, first[1])
        worker.submit(2, model.policy)
    assert not worker._process.is_alive()  # closed with a request outstanding: stopped at once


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


class _ScriptedWorker:
    """Answers with preset success rates, when the test says the results have arrived."""

    def __init__(self, success: dict[int, float]) -> None:
        self.success, self.sent, self.arrived = success, [], 0

    def submit(self, tag, policy) -> None:
        self.sent.append(tag)

    def _result(self, tag) -> tuple:
        return tag, {"success_rate": self.success[tag], "cycle_time_s": 5.0}

    def poll(self) -> list:
        ready, self.sent = self.sent[:self.arrived], self.sent[self.arrived:]
        self.arrived = 0
        return [self._result(tag) for tag in ready]

    def wait(self) -> tuple:
        return self._result(self.sent.pop(0))


@pytest.mark.parametrize("late", [False, True])
def test_with_a_worker_a_run_stops_at_the_evaluation_that_reached_the_target_and_keeps_no_later_one(late):
    model, history = _model(), []
    worker = _ScriptedWorker({60: 1.0, 120: 0.0})
    evaluator = PeriodicEval("t", None, 60, 1, 0, TaskMetricsCallback(), history, 0.0, stop_at_success=0.95,
                             worker=worker)
    evaluator.init_callback(model)
    evaluator.update_locals({"infos": [{}]})

    def step(n: int, arrived: int = 0) -> bool:
        model.num_timesteps, worker.arrived = n, arrived
        return evaluator.on_step()

    assert step(60)  # sent; training goes on while the worker evaluates
    if late:  # the 120 evaluation went out before the 60 one came back
        assert step(120) and worker.sent == [60, 120]
        assert not step(121, arrived=2)
    else:
        assert not step(120, arrived=1) and worker.sent == []  # reached: nothing more is sent
    evaluator.flush()
    assert [h["env_steps"] for h in history] == [60] and evaluator.pending() == []


def test_a_run_stopped_by_a_worker_result_gets_back_the_weights_that_reached_the_target():
    """Training went on while the worker evaluated; the stopped model is the evaluated policy, as in place."""
    model, history = _model(), []
    worker = _ScriptedWorker({60: 1.0})
    evaluator = PeriodicEval("t", None, 60, 1, 0, TaskMetricsCallback(), history, 0.0, stop_at_success=0.95,
                             worker=worker)
    evaluator.init_callback(model)
    evaluator.update_locals({"infos": [{}]})
    model.num_timesteps = 60
    assert evaluator.on_step()
    evaluated = {k: v.clone() for k, v in model.policy.state_dict().items()}
    with th.no_grad():  # the gradient steps taken while the worker evaluated
        for p in model.policy.parameters():
            p.add_(1.0)
    model.num_timesteps, worker.arrived = 75, 1
    assert not evaluator.on_step()
    assert evaluator.stopped_at == 60 and model.num_timesteps == 75
    now = model.policy.state_dict()
    assert all(th.equal(now[k], v) for k, v in evaluated.items()), "the policy is the one the worker scored"


def test_a_stop_found_after_learn_returned_still_restores_the_evaluated_weights():
    """SB3 trains once more after the last rollout, so weights at the evaluated step count are not the scored ones;
    the flush after ``learn()`` (or a checkpoint's) sets them back, and keeps them set back until training stops."""
    model, history = _model(), []
    evaluator = PeriodicEval("t", None, 60, 1, 0, TaskMetricsCallback(), history, 0.0, stop_at_success=0.95,
                             worker=_ScriptedWorker({60: 1.0}))
    evaluator.init_callback(model)
    evaluator.update_locals({"infos": [{}]})
    model.num_timesteps = 60
    evaluator.on_step()
    evaluated = {k: v.clone() for k, v in model.policy.state_dict().items()}

    def train_a_little() -> None:
        with th.no_grad():
            for p in model.policy.parameters():
                p.add_(1.0)

    train_a_little()
    evaluator.flush()  # at the same step count
    assert evaluator.stopped_at == 60 and evaluator.pending() == []
    assert all(th.equal(model.policy.state_dict()[k], v) for k, v in evaluated.items())
    train_a_little()  # the gradient steps after a checkpoint's flush, before the next env step
    model.num_timesteps = 61
    assert not evaluator.on_step()
    assert all(th.equal(model.policy.state_dict()[k], v) for k, v in evaluated.items())
