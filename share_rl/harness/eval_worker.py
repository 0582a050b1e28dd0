"""Periodic evaluations in a worker process, so that a run alone on the machine trains while it evaluates.

Two torch threads buy a SHaRe-RL run little over one (docs/notes.md, "Learning speed"), so a run alone
leaves about a core idle; this worker uses it for the deterministic evaluations. The worker holds its own
evaluation env (built by a picklable factory, with its own frozen encoder) and receives the policy's
weights with each request (SB3's ``BasePolicy.save`` format, a few MB, written to the worker by a
queue's feeder thread); the training process sends a request and goes on stepping. Results come back in request order. The evaluation itself is the same
:func:`~share_rl.harness.evaluation.evaluate` on the same seeds, so a result matches what the training
process would have measured in place (bit for bit when both use one torch thread; other thread counts
can round matrix products differently). The worker ignores SIGINT and SIGTERM: the training process
handles them (it checkpoints and stops the worker).
"""

from __future__ import annotations

import io
import multiprocessing as mp
import signal
import traceback
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import torch as th
from stable_baselines3.common.policies import BasePolicy

#: How long :meth:`EvaluationWorker.close` waits for the worker to exit before terminating it.
CLOSE_TIMEOUT_S = 30.0


class EvaluationWorkerError(RuntimeError):
    """The worker process failed (its traceback is the message) or died."""


def _serve(requests, conn, make_env: Callable[[], gym.Env], episodes: int, seed: int, threads: int) -> None:
    from share_rl.harness.evaluation import evaluate

    # a Ctrl-C reaches the whole process group: the training process saves its checkpoint and stops us
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    th.set_num_threads(threads)
    try:
        env = make_env()
    except Exception:  # noqa: BLE001  (reported to the training process, which raises it)
        conn.send(("error", None, traceback.format_exc()))
        return
    while True:
        try:
            request = requests.get()
        except (EOFError, OSError):  # the training process is gone
            break
        if request is None:
            break
        tag, policy_class, weights = request
        try:
            policy = policy_class.load(io.BytesIO(weights), device="cpu")
            policy.set_training_mode(False)
            result = evaluate(lambda obs: policy.predict(obs, deterministic=True)[0], env, episodes, seed)
            conn.send(("result", tag, result))
        except (BrokenPipeError, EOFError):  # the training process is gone
            break
        except Exception:  # noqa: BLE001
            conn.send(("error", tag, traceback.format_exc()))
    env.close()


class EvaluationWorker:
    """A process that evaluates policies on its own env, ``episodes`` rollouts on ``seed``'s evaluation seeds.

    :param make_env: builds the evaluation env in the worker (picklable: a module-level function or a
        ``functools.partial`` of one).
    :param threads: torch threads of the worker.
    """

    def __init__(self, make_env: Callable[[], gym.Env], episodes: int, seed: int, threads: int = 1) -> None:
        ctx = mp.get_context("spawn")  # a fresh interpreter: no forked torch thread pools or GL contexts
        # requests through a queue, whose feeder thread writes them: submitting never waits for a busy worker
        self._requests = ctx.Queue()
        self._conn, child = ctx.Pipe(duplex=False)
        self._process = ctx.Process(target=_serve, args=(self._requests, child, make_env, episodes, seed, threads),
                                    daemon=True, name="share-rl-eval")
        self._process.start()
        child.close()
        self._outstanding: list[Any] = []

    @property
    def outstanding(self) -> list[Any]:
        """The tags of the requests sent and not answered yet, oldest first."""
        return list(self._outstanding)

    def submit(self, tag: Any, policy: BasePolicy) -> None:
        """Ask for an evaluation of ``policy`` as it is now (its weights are copied before this returns)."""
        if not self._process.is_alive():  # say why when it told us
            while self._conn.poll():
                self._receive()
            raise EvaluationWorkerError(f"the evaluation worker is gone (exit code {self._process.exitcode})")
        buffer = io.BytesIO()
        policy.save(buffer)
        self._requests.put((tag, type(policy), buffer.getvalue()))
        self._outstanding.append(tag)

    def poll(self) -> list[tuple[Any, dict]]:
        """``(tag, result)`` of the evaluations finished so far, without waiting.

        :raises EvaluationWorkerError: the worker reported an error or died.
        """
        done = []
        while self._outstanding and self._conn.poll():
            done.append(self._receive())
        return done

    def wait(self) -> tuple[Any, dict]:
        """``(tag, result)`` of the oldest outstanding evaluation, waiting for it.

        :raises EvaluationWorkerError: nothing is outstanding, or the worker reported an error or died.
        """
        if not self._outstanding:
            raise EvaluationWorkerError("no evaluation is outstanding")
        while not self._conn.poll(timeout=1.0):
            if not self._process.is_alive():
                raise EvaluationWorkerError(f"the evaluation worker died (exit code {self._process.exitcode}) "
                                            f"with evaluations {self._outstanding} outstanding")
        return self._receive()

    def _receive(self) -> tuple[Any, dict]:
        try:
            kind, tag, payload = self._conn.recv()
        except EOFError:
            raise EvaluationWorkerError(f"the evaluation worker closed its pipe (exit code {self._process.exitcode})"
                                        ) from None
        if kind == "error":
            what = "could not build its evaluation env" if tag is None else f"failed on request {tag!r}"
            raise EvaluationWorkerError(f"the evaluation worker {what}:\n{payload}")
        self._outstanding.remove(tag)
        return tag, payload

    def close(self) -> None:
        """Stop the worker; with evaluations outstanding (an interrupted run) at once, dropping them."""
        if self._process.is_alive() and not self._outstanding:
            self._requests.put(None)
            self._process.join(timeout=CLOSE_TIMEOUT_S)
        if self._process.is_alive():
            self._process.kill()  # it ignores SIGINT and SIGTERM
            self._process.join(timeout=5.0)
        self._requests.cancel_join_thread()  # requests it never read: do not wait to flush them
        self._requests.close()
        self._conn.close()

    def __enter__(self) -> EvaluationWorker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
