"""Training callbacks of the harness: periodic evaluation, a wall-clock budget, the occupancy record."""

from __future__ import annotations

import resource
import time
from typing import Callable

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from share_rl.harness.evaluation import evaluate, model_policy
from share_rl_algos.common.callbacks import TaskMetricsCallback


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far (buffers included), MB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class PeriodicEval(BaseCallback):
    """Every ``every`` env steps: deterministic evaluation + training-side rates, appended to ``history``.

    Logged as ``eval/success_rate``, ``eval/cycle_time_s`` (TensorBoard/CSV) next to the training
    episodes' ``rollout/*`` keys of :class:`TaskMetricsCallback`.

    :param worker: evaluate in this worker process while training goes on
        (:class:`~share_rl.harness.eval_worker.EvaluationWorker`); ``None``: in place, training waits. With a
        worker an entry is appended when its result arrives; its ``env_steps`` are those of the evaluated
        policy, its ``wall_time_s`` the run's clock at the arrival. A run stopped at ``stop_at_success``
        has trained on past the evaluated step until the result came back; its policy's weights are then
        set back to those the worker evaluated (:attr:`stopped_at` names that step), so that the stopped
        model, its checkpoint and its final evaluation are the policy that reached the target, as in
        place (the replay buffer, the optimizers, the temperature and the step count keep the later steps).
    :param pending: training-side fields of evaluations a checkpoint left outstanding (``pending()``);
        :meth:`resubmit` sends them again once the resumed model is at their step.
    """

    def __init__(self, name: str, eval_env: gym.Env | None, every: int, episodes: int, seed: int,
                 metrics: TaskMetricsCallback, history: list, wall_offset: float,
                 stop_at_success: float | None = None, worker=None, pending: list[dict] | None = None) -> None:
        super().__init__()
        if eval_env is None and worker is None:
            raise ValueError("PeriodicEval needs an eval_env to evaluate in place, or a worker")
        self.name, self.eval_env, self.every, self.episodes, self.seed = name, eval_env, every, episodes, seed
        self.stop_at_success = stop_at_success
        self.metrics, self.history = metrics, history
        self.worker = worker
        self._pending: dict[int, dict] = {int(p["env_steps"]): dict(p) for p in (pending or [])}
        self._snapshots: dict[int, dict] = {}  # the weights sent to the worker, while a stop may need them
        self._stop_weights: dict | None = None  # the evaluated weights a worker-stopped run goes back to
        self._reached = False
        #: The env step of the evaluation that reached ``stop_at_success`` (``None``: not reached).
        self.stopped_at: int | None = None
        self.start = time.perf_counter() - wall_offset
        self.interventions = self.steps = 0

    def wall_time(self) -> float:
        return time.perf_counter() - self.start

    def pending(self) -> list[dict]:
        """Training-side fields of the evaluations sent to the worker and not back yet (for a checkpoint); none
        once the run reached ``stop_at_success`` (an in-place run would not have taken them)."""
        return [] if self._reached else [self._pending[n] for n in sorted(self._pending)]

    def resubmit(self, model) -> list[int]:
        """Send the evaluations a checkpoint left outstanding at ``model``'s step again; returns the steps
        dropped because the model is no longer the one they evaluate (it saved at another step)."""
        dropped = [n for n in self._pending if n != model.num_timesteps]
        for n in dropped:
            del self._pending[n]
        if self._pending:
            self.model = model
            for n in sorted(self._pending):  # a copy: evaluating in place pops the entry
                self._send(n)
        return dropped

    def flush(self, before: int | None = None) -> None:
        """Wait for the worker's outstanding evaluations (``before``: only those of earlier steps)."""
        if self.worker is None:
            return
        while any(before is None or n < before for n in self._pending):
            self._record(*self.worker.wait())  # results come back oldest first

    def _send(self, n: int) -> None:
        if self.worker is not None:
            if self.stop_at_success is not None:
                self._snapshots[n] = {k: v.detach().clone() for k, v in self.model.policy.state_dict().items()}
            self.worker.submit(n, self.model.policy)
        else:
            self._record(n, evaluate(model_policy(self.model), self.eval_env, self.episodes, self.seed))

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            self.interventions += int(bool(info.get("intervention", False)))
            self.steps += 1
        if self.worker is not None and self._pending:
            for n, result in self.worker.poll():
                self._record(n, result)
        n = self.num_timesteps
        if n % self.every == 0 and not self._reached:
            recent = [e for e in self.metrics.episodes if e["env_steps"] > n - self.every]
            self._pending[n] = dict(env_steps=int(n), intervention_rate=self.interventions / max(1, self.steps),
                                    train_success_rate=float(np.mean([e["success"] for e in recent])) if recent
                                    else None, train_episodes=len(recent))
            self.interventions = self.steps = 0
            self._send(n)
        if self._reached:
            if self._stop_weights is not None:  # a checkpoint's flush found the stop and training went on since
                self.model.policy.load_state_dict(self._stop_weights)
            print(f"[{self.name}] reached {100 * self.stop_at_success:.0f} % success: training stops", flush=True)
            return False
        return True

    def _record(self, n: int, result: dict) -> None:
        fields = self._pending.pop(n)
        snapshot = self._snapshots.pop(n, None)
        if self._reached:  # sent before the target's result came back: the in-place run never took these
            return
        result.update(fields, wall_time_s=self.wall_time(), peak_rss_mb=peak_rss_mb())
        self.history.append(result)
        self.logger.record("eval/success_rate", result["success_rate"])
        self.logger.record("eval/cycle_time_s", result["cycle_time_s"])
        self.logger.record("rollout/intervention_rate_steps", result["intervention_rate"])
        train = "-" if result["train_success_rate"] is None else f"{100 * result['train_success_rate']:.0f} %"
        print(f"[{self.name}] {n} env steps | eval success {100 * result['success_rate']:.0f} % "
              f"({self.episodes} rollouts), cycle {result['cycle_time_s']:.1f} s | training: success {train} "
              f"of {result['train_episodes']} episodes, interventions {100 * result['intervention_rate']:.0f} % of steps | "
              f"wall {result['wall_time_s']:.0f} s, peak RSS {result['peak_rss_mb']:.0f} MB", flush=True)
        if self.stop_at_success is not None and result["success_rate"] >= self.stop_at_success:
            self._reached, self.stopped_at = True, n
            if snapshot is not None:  # trained on while the worker evaluated (even at step n: SB3 trains after it)
                self._stop_weights = snapshot
                self._snapshots.clear()
                self.model.policy.load_state_dict(snapshot)
                print(f"[{self.name}] trained on to {self.model.num_timesteps} env steps while the worker evaluated; "
                      f"the policy is set back to its weights at {n}", flush=True)


class WallBudget(BaseCallback):
    """Stop ``learn()`` once ``clock()`` (the run's wall time, resumes included) reaches ``budget_s``."""

    def __init__(self, budget_s: float, clock: Callable[[], float]) -> None:
        super().__init__()
        self.budget_s, self.clock = float(budget_s), clock

    def spent(self) -> bool:
        return self.clock() >= self.budget_s

    def _on_step(self) -> bool:
        return not self.spent()


class OccupancyCallback(BaseCallback):
    """TCP (x, z) in mm of every autonomous (not intervened) training step, for the occupancy figure."""

    def __init__(self, points: list) -> None:
        super().__init__()
        self.points = points

    def _on_step(self) -> bool:
        envs = getattr(self.training_env, "envs", [])
        for env, info in zip(envs, self.locals["infos"]):
            if not info.get("intervention", False):
                x, _, z = env.unwrapped.sim.tcp_pose6()[:3]
                self.points.append((round(float(x) * 1e3, 2), round(float(z) * 1e3, 2)))
        return True
