"""The learner: an SB3 off-policy model in the driver process, fed by Ray rollout actors.

See :mod:`share_rl_algos.distributed` for the design (transport, back-pressure, fault tolerance,
weight broadcast). :func:`learn_distributed` is the one-call entry point.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.type_aliases import MaybeCallback, TrainFrequencyUnit
from stable_baselines3.common.vec_env import VecTransposeImage, unwrap_vec_wrapper

from share_rl_algos.common.callbacks import resume as resume_checkpoint
from share_rl_algos.common.callbacks import save_checkpoint
from share_rl_algos.distributed.actor import EnvFactory, RolloutActor, acting_module, policy_factory
from share_rl_algos.distributed.assembler import EpisodeAssembler
from share_rl_algos.distributed.cluster import connect, require_ray
from share_rl_algos.distributed.protocol import ProtocolMismatchError, handshake_info

UPDATE_MODES = ("utd", "async")
RECONNECT_DELAY_S = 0.5  # between handshake attempts with a restarting actor
WAIT_S = 30.0  # longest wait for a request when there is nothing else to do


def _resumed_seed(seed: int, num_timesteps: int) -> int:
    """The actors' base seed of a run resumed at ``num_timesteps``: new streams, not the first run's.

    Hashed rather than ``seed + num_timesteps``: the actors add ``1000 * actor_index + slot``, so a
    plain offset of a multiple of 1000 would replay another actor's episodes.
    """
    return int(np.random.SeedSequence([seed, num_timesteps]).generate_state(1)[0] % 2**31)


def _actor_errors(ray) -> tuple[type[BaseException], ...]:
    """The exceptions of a dead or restarting actor (``ActorUnavailableError`` is Ray >= 2.22)."""
    names = ("RayActorError", "ActorUnavailableError")
    return tuple(getattr(ray.exceptions, n) for n in names if hasattr(ray.exceptions, n))


def _row(data, i: int):
    """Row ``i`` of stacked observations, keeping a leading batch dimension of 1."""
    if isinstance(data, dict):
        return {k: v[i : i + 1] for k, v in data.items()}
    return data[i : i + 1]


def _item(data, i: int):
    if isinstance(data, dict):
        return {k: v[i] for k, v in data.items()}
    return data[i]


class DistributedTrainer:
    """Train ``model`` on transitions streamed by ``len(env_factories)`` Ray actors.

    :param model: an SB3 off-policy model (RLPD, SAC, HILSAC, TD3, ...) built on one local env of the
        same spaces (the learner never steps it; ``n_envs`` must be 1). Its replay buffer
        (e.g. :class:`~share_rl_algos.common.buffers.DemoOnlineReplayBuffer` with intervention
        routing), ``learning_starts``, ``train_freq``, ``gradient_steps``, ``batch_size`` and
        ``action_noise`` (sent to the actors) apply as in ``model.learn``. Models that explore in
        ``model.predict`` (DQN's epsilon-greedy) are refused.
    :param env_factories: one entry per actor: a factory (callable or Gymnasium id) or a list of
        factories (an actor owning several envs). Factories must be picklable.
    :param address: ``None`` for a local Ray instance, else a cluster address (``"host:port"``,
        ``"ray://host:port"``, ``"auto"``).
    :param num_cpus: logical CPUs of a local instance (default: max(cores, actor CPUs)).
    :param chunk_steps: transitions per actor request.
    :param max_inflight: requests queued per actor (back-pressure bound: an actor never holds more
        than ``max_inflight * chunk_steps`` unconsumed transitions).
    :param broadcast_period_s: push new weights to all actors at this period (``None``: never on a timer).
    :param broadcast_on_episode_end: push new weights to an actor when one of its episodes is committed.
    :param updates: ``"utd"``: ``gradient_steps`` per ``train_freq`` committed env steps, as in
        ``model.learn``; ``"async"``: train continuously while the actors collect (the update-to-data
        ratio then follows the speeds of learner and actors).
    :param checkpoint_path: folder for :func:`~share_rl_algos.common.callbacks.save_checkpoint`
        (model + buffers + ``state.json``); written every ``checkpoint_every`` env steps and at the end.
    :param checkpoint_every: env steps between checkpoints (``None``: only at the end of ``learn``).
    :param max_actor_restarts: Ray restarts of each actor process before it is given up.
    :param actor_num_cpus: logical CPUs each actor reserves.
    :param name: prefix of the named actors (``{name}-actor-{i}``); a new trainer with the same name
        in the same Ray namespace reconnects to living actors instead of starting new ones.
    :param detached: actors outlive this process (a restarted learner on a cluster reconnects to them).
    :param seed: base seed of the actors' env resets and random actions.
    :param deterministic: actors act with the policy mean.
    :param policy_version: first version number (resumed runs continue their counter).
    :param start_timeout_s: how long to wait for all actors to start and answer the handshake.
    :param stall_timeout_s: an actor that answers none of its requests for this long (stuck in
        ``env.step``) is killed and restarted like a crashed one (``None``: wait forever).
    :param verbose: 1 prints actor restarts and broadcasts.
    :param run_inputs: JSON-serialisable facts about what the run trains on (env id, operator version, encoder
        weights, ...), kept in every checkpoint's ``state.json`` as ``inputs`` for a resuming caller to check.
    """

    def __init__(self, model: OffPolicyAlgorithm, env_factories: Sequence[EnvFactory | Sequence[EnvFactory]], *,
                 address: str | None = None, num_cpus: int | None = None, chunk_steps: int = 10,
                 max_inflight: int = 2, broadcast_period_s: float | None = 4.0,
                 broadcast_on_episode_end: bool = True, updates: str = "utd",
                 checkpoint_path: str | Path | None = None, checkpoint_every: int | None = None,
                 max_actor_restarts: int = 10, actor_num_cpus: float = 1.0, name: str = "share_rl",
                 detached: bool = False, seed: int | None = 0, deterministic: bool = False, policy_version: int = 0,
                 start_timeout_s: float = 120.0, stall_timeout_s: float | None = 300.0, verbose: int = 0,
                 run_inputs: dict[str, Any] | None = None) -> None:
        if not isinstance(model, OffPolicyAlgorithm):
            raise TypeError(f"distributed training needs an SB3 off-policy algorithm, got {type(model).__name__}")
        if type(model).predict is not BaseAlgorithm.predict:
            raise TypeError(f"{type(model).__name__} explores in model.predict (e.g. DQN's epsilon-greedy), which the "
                            "rollout actors do not run (they act with policy.predict + action_noise): use a policy "
                            "that explores by itself (SAC, TD3, RLPD, ...)")
        if model.n_envs != 1:
            raise ValueError(f"build the learner's model on one env (n_envs=1), got n_envs={model.n_envs}: "
                             "parallelism comes from the actors")
        if model._vec_normalize_env is not None:
            raise ValueError("VecNormalize is not supported by the distributed learner: normalize inside the env")
        if updates not in UPDATE_MODES:
            raise ValueError(f"updates must be one of {UPDATE_MODES}, got {updates!r}")
        if not env_factories:
            raise ValueError("need at least one actor (env_factories is empty)")
        if chunk_steps < 1 or max_inflight < 1:
            raise ValueError(f"chunk_steps and max_inflight must be >= 1, got {chunk_steps}, {max_inflight}")
        if checkpoint_every is not None and checkpoint_every < 1:
            raise ValueError(f"checkpoint_every must be >= 1, got {checkpoint_every}")
        if stall_timeout_s is not None and stall_timeout_s <= 0:
            raise ValueError(f"stall_timeout_s must be > 0 or None, got {stall_timeout_s}")
        self.model = model
        self.factories = [list(f) if isinstance(f, (list, tuple)) else [f] for f in env_factories]
        self.address, self.num_cpus = address, num_cpus
        self.chunk_steps, self.max_inflight = int(chunk_steps), int(max_inflight)
        self.broadcast_period_s, self.broadcast_on_episode_end = broadcast_period_s, bool(broadcast_on_episode_end)
        self.updates = updates
        self.checkpoint_path = Path(checkpoint_path) if checkpoint_path is not None else None
        self.checkpoint_every = checkpoint_every
        self.max_actor_restarts, self.actor_num_cpus = int(max_actor_restarts), float(actor_num_cpus)
        self.name, self.detached, self.seed, self.deterministic = name, bool(detached), seed, bool(deterministic)
        self.start_timeout_s, self.verbose = float(start_timeout_s), int(verbose)
        self.run_inputs = dict(run_inputs) if run_inputs is not None else None
        self.stall_timeout_s = None if stall_timeout_s is None else float(stall_timeout_s)
        self.policy_version = int(policy_version)
        self.assembler = EpisodeAssembler()
        self.actors: list[Any] = []
        self.alive: list[bool] = []
        self.incarnations: list[list[str]] = []
        self.actor_versions: list[int] = []  # last policy version seen in each actor's chunks
        self.failures = 0
        self.history: list[dict[str, Any]] = []  # one entry per committed episode: actor, incarnation, length
        self._pending: dict[Any, tuple[str, int]] = {}
        self._reconnect_at: dict[int, float] = {}  # actor -> when to try the handshake again
        self._answered_at: list[float] = []  # actor -> last answer (or first request after an idle spell)
        self._sent_version: list[int] = []
        self._weights_ref = None
        self._snapshot_updates = -1
        self._last_broadcast = 0.0
        self._steps_since_train = 0
        self._episodes_since_train = 0
        self._last_checkpoint = model.num_timesteps
        self._started = False
        self._stop = False
        self._ray = None

    # ------------------------------------------------------------------ lifecycle

    @classmethod
    def from_checkpoint(cls, algorithm: type[OffPolicyAlgorithm], path: str | Path, env,
                        env_factories: Sequence[EnvFactory | Sequence[EnvFactory]], **kwargs: Any):
        """A trainer on the model and buffers of a :func:`save_checkpoint` folder (a restarted learner).

        The policy-version counter and the distributed counters continue from the checkpoint, and
        new actors get a seed derived from ``seed`` and the step count (so they do not replay the
        first run's episodes); continue with ``trainer.learn(remaining, reset_num_timesteps=False)``.
        Returns ``(trainer, state)``.
        """
        model, state = resume_checkpoint(algorithm, path, env)
        kwargs.setdefault("policy_version", int(state.get("policy_version", 0)))
        kwargs.setdefault("checkpoint_path", path)
        seed = kwargs.get("seed", 0)
        if seed is not None and model.num_timesteps > 0:
            kwargs["seed"] = _resumed_seed(seed, model.num_timesteps)
        trainer = cls(model, env_factories, **kwargs)
        trainer._restore(state.get("distributed", {}))
        return trainer, state

    def start(self) -> None:
        """Connect to Ray, create (or find) the actors, handshake with each and push the weights."""
        if self._started:
            return
        n = len(self.factories)
        if self.address is None and self.num_cpus is None:
            self.num_cpus = max(os.cpu_count() or 1, math.ceil(n * self.actor_num_cpus))
        connect(self.address, num_cpus=self.num_cpus)
        ray = self._ray = require_ray()
        remote_cls = ray.remote(RolloutActor)
        recipe = policy_factory(self.model)
        for i, factories in enumerate(self.factories):
            options = dict(name=f"{self.name}-actor-{i}", get_if_exists=True, max_restarts=self.max_actor_restarts,
                           max_task_retries=0, num_cpus=self.actor_num_cpus)
            if self.detached:
                options["lifetime"] = "detached"
            self.actors.append(remote_cls.options(**options).remote(factories, recipe, i, self.seed, self.deterministic,
                                                                    self.model.action_noise))
        self.alive = [True] * n
        self.incarnations = [self.incarnations[i] if i < len(self.incarnations) else [] for i in range(n)]
        self.actor_versions = [-1] * n
        self._sent_version = [-1] * n
        self._answered_at = [time.monotonic()] * n
        refs = [self._submit_connect(i) for i in range(n)]
        try:
            ready, _ = ray.wait(refs, num_returns=n, timeout=self.start_timeout_s)
            if len(ready) < n:
                raise TimeoutError(
                    f"only {len(ready)} of {n} actors started within {self.start_timeout_s:.0f} s; the cluster has "
                    f"{ray.cluster_resources().get('CPU', 0):g} CPUs and the actors need {n * self.actor_num_cpus:g} "
                    "(lower actor_num_cpus, start fewer actors or add nodes)")
            for ref in refs:
                kind, i = self._pending.pop(ref)
                self._on_connected(i, self._get(ref))
        except BaseException:
            self.close()
            raise
        self._started = True

    def close(self, kill_actors: bool = True, timeout_s: float = 10.0) -> None:
        """Stop (by default) the actors; with ``kill_actors=False`` they stay for a new learner to reconnect.

        Asks the actors to close their envs (waiting up to ``timeout_s``), kills them, then waits (up
        to ``timeout_s`` again) until Ray has released the actor names, so that a new trainer with
        the same ``name`` starts fresh actors instead of finding dying ones.
        """
        ray = self._ray
        if ray is not None and kill_actors and self.actors:
            closing = [actor.close.remote() for actor in self.actors]
            ray.wait(closing, num_returns=len(closing), timeout=timeout_s)  # a dead actor's ref is ready too
            for actor in self.actors:
                ray.kill(actor, no_restart=True)
            deadline = time.monotonic() + timeout_s
            for i in range(len(self.actors)):
                while time.monotonic() < deadline:
                    try:
                        ray.get_actor(f"{self.name}-actor-{i}")
                    except ValueError:  # the name is free
                        break
                    time.sleep(0.05)
        self._pending.clear()
        self._reconnect_at.clear()
        self.actors, self._started = [], False

    def __enter__(self) -> DistributedTrainer:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ training

    def learn(self, total_timesteps: int, callback: MaybeCallback = None, log_interval: int | None = 4,
              tb_log_name: str = "run", reset_num_timesteps: bool = True, progress_bar: bool = False):
        """``model.learn`` with the actors as the env: same callbacks, logger keys, counters; returns the model.

        Episodes are committed whole, so training stops after the chunk whose episodes reach
        ``total_timesteps`` (the count may overshoot by up to an episode and a chunk per actor), and
        a callback returning False stops training after the episodes of the current chunk are stored.
        """
        self.start()
        model = self.model
        total_timesteps, callback = model._setup_learn(total_timesteps, callback, reset_num_timesteps, tb_log_name,
                                                       progress_bar)
        callback.on_training_start(locals(), globals())
        self._total, self._callback, self._log_interval = total_timesteps, callback, log_interval
        self._last_checkpoint = model.num_timesteps
        self._start_time = time.perf_counter()
        self._start_steps = model.num_timesteps
        self._stop = False
        for i in range(len(self.actors)):
            self._fill(i)
        keep_going = True
        while keep_going and model.num_timesteps < total_timesteps:
            self._reconnect_due()
            self._kill_stalled()
            can_train = self.updates == "async" and self._past_learning_starts()
            timeout = 0 if can_train else (RECONNECT_DELAY_S if self._reconnect_at else
                                           min(WAIT_S, self.stall_timeout_s or WAIT_S))
            for ref in self._ready(timeout):
                keep_going = self._handle(ref) and keep_going
            if can_train and keep_going:
                model.train(gradient_steps=max(1, model.gradient_steps), batch_size=model.batch_size)
            self._maybe_broadcast()
            self._maybe_checkpoint()
            if not any(self.alive):
                raise RuntimeError(f"all {len(self.actors)} actors died (each was restarted up to "
                                   f"{self.max_actor_restarts} times); see the Ray logs for the cause")
        callback.on_training_end()
        if self.checkpoint_path is not None:
            self.save()
        return model

    def save(self, path: str | Path | None = None) -> Path:
        """Checkpoint the model, both buffers and the distributed counters (atomic, see ``save_checkpoint``)."""
        path = Path(path) if path is not None else self.checkpoint_path
        if path is None:
            raise ValueError("no checkpoint path: pass one or set checkpoint_path")
        distributed = {**self.stats(), "incarnations": self.incarnations, "steps_since_train": self._steps_since_train,
                       "episodes_since_train": self._episodes_since_train}
        extra = {"policy_version": self.policy_version, "distributed": distributed}
        if self.run_inputs is not None:
            extra["inputs"] = self.run_inputs
        return save_checkpoint(self.model, path, extra)

    def stats(self) -> dict[str, Any]:
        """Counters: policy version, actors alive, restarts, committed / discarded steps and episodes."""
        a = self.assembler
        return {"policy_version": self.policy_version, "actors": len(self.alive), "actors_alive": int(sum(self.alive)),
                "actor_restarts": int(sum(max(0, len(x) - 1) for x in self.incarnations)),
                "actor_failures": self.failures, "committed_steps": a.committed_steps,
                "committed_episodes": a.committed_episodes, "discarded_steps": a.discarded_steps,
                "discarded_episodes": a.discarded_episodes, "staged_steps": a.staged_steps(),
                "inflight_requests": sum(1 for kind, _ in self._pending.values() if kind == "collect"),
                "actor_policy_versions": list(self.actor_versions)}

    def _restore(self, saved: dict[str, Any]) -> None:
        """Continue the counters of a :meth:`save` (``state["distributed"]``) in this new trainer."""
        a = self.assembler
        for key in ("committed_steps", "committed_episodes", "discarded_steps", "discarded_episodes"):
            setattr(a, key, int(saved.get(key, 0)))
        self.failures = int(saved.get("actor_failures", 0))
        self.incarnations = [list(x) for x in saved.get("incarnations", [])]
        self._steps_since_train = int(saved.get("steps_since_train", 0))
        self._episodes_since_train = int(saved.get("episodes_since_train", 0))

    # ------------------------------------------------------------------ requests

    def _submit(self, i: int, kind: str, ref) -> Any:
        if not any(j == i for _, j in self._pending.values()):  # idle until now: the stall clock starts here
            self._answered_at[i] = time.monotonic()
        self._pending[ref] = (kind, i)
        return ref

    def _connecting(self, i: int) -> bool:
        """A handshake with actor ``i`` is pending."""
        return any(k == "connect" and j == i for k, j in self._pending.values())

    def _submit_connect(self, i: int):
        learner = handshake_info()
        space = self.model.env.get_attr("observation_space")[0]  # the raw env's (no VecTransposeImage)
        return self._submit(i, "connect", self.actors[i].connect.remote(learner, space, self.model.action_space))

    def _fill(self, i: int) -> None:
        if not self.alive[i] or self._connecting(i):
            return
        inflight = sum(1 for kind, j in self._pending.values() if kind == "collect" and j == i)
        random_actions = self.model.num_timesteps < self.model.learning_starts and not (
            self.model.use_sde and self.model.use_sde_at_warmup)
        for _ in range(self.max_inflight - inflight):
            self._submit(i, "collect", self.actors[i].collect.remote(self.chunk_steps, random_actions))

    def _get(self, ref):
        ray = self._ray
        try:
            return ray.get(ref)
        except ray.exceptions.RayTaskError as err:
            cause = getattr(err, "cause", None)
            if isinstance(cause, ProtocolMismatchError):
                raise ProtocolMismatchError(str(cause)) from None
            if isinstance(cause, (ValueError, TypeError)):
                raise type(cause)(str(cause)) from err
            raise

    def _ready(self, timeout: float) -> list:
        """Every finished request (all actors get served, not only the first in the list), waiting up
        to ``timeout`` seconds for one when none is."""
        refs = list(self._pending)
        if not refs:
            time.sleep(min(timeout, RECONNECT_DELAY_S))
            return []
        ready, _ = self._ray.wait(refs, num_returns=len(refs), timeout=0)
        if not ready and timeout > 0:
            ready, _ = self._ray.wait(refs, num_returns=1, timeout=timeout)
        return ready

    def _handle(self, ref) -> bool:
        """Process a finished request; an actor's chunks are consumed in the order it produced them
        (``ray.wait`` may report a later one first: the earlier ones are then finished too)."""
        if ref not in self._pending:  # already consumed in order, before the ready list reached it
            return True
        kind, i = self._pending[ref]
        if kind == "collect":
            earlier = [r for r, (k, j) in self._pending.items() if k == "collect" and j == i]
            keep_going = True
            for r in earlier[: earlier.index(ref) + 1]:
                if r in self._pending:
                    keep_going = self._handle_one(r) and keep_going
            return keep_going
        return self._handle_one(ref)

    def _handle_one(self, ref) -> bool:
        kind, i = self._pending.pop(ref)
        ray = self._ray
        try:
            result = self._get(ref)
        except _actor_errors(ray) as err:
            self._on_failure(i, kind, err)
            return True
        self._answered_at[i] = time.monotonic()
        if kind == "connect":
            self._on_connected(i, result)
            self._fill(i)
            return True
        if kind == "weights":
            return True
        keep_going = self._consume(i, result)
        self._fill(i)
        return keep_going

    def _on_connected(self, i: int, info: dict[str, Any]) -> None:
        incarnations = self.incarnations[i]
        if not incarnations or incarnations[-1] != info["incarnation"]:
            incarnations.append(info["incarnation"])
            if len(incarnations) > 1 and self.verbose:
                print(f"[distributed] actor {i} restarted (incarnation {len(incarnations)}, pid {info['pid']})",
                      flush=True)
        self.assembler.discard_actor(i)  # a (re)connected actor starts fresh episodes
        self._sent_version[i] = -1
        self._push(i)

    def _on_failure(self, i: int, kind: str, err: Exception) -> None:
        self.failures += 1
        self.assembler.discard_actor(i)
        unavailable = type(err).__name__ == "ActorUnavailableError"  # restarting: transient
        if kind == "connect" and not unavailable:  # the actor died and Ray gave up restarting it
            self.alive[i] = False
            self._reconnect_at.pop(i, None)
            if self.verbose:
                print(f"[distributed] actor {i} is gone for good: {err.__class__.__name__}", flush=True)
            for ref in [r for r, (_, j) in self._pending.items() if j == i]:
                del self._pending[ref]
            return
        if i not in self._reconnect_at and not self._connecting(i):
            if self.verbose and kind != "connect":
                print(f"[distributed] actor {i} failed ({err.__class__.__name__}); reconnecting", flush=True)
            self._reconnect_at[i] = time.monotonic() + RECONNECT_DELAY_S

    def _reconnect_due(self) -> None:
        now = time.monotonic()
        for i in [i for i, at in self._reconnect_at.items() if at <= now]:
            del self._reconnect_at[i]
            self._submit_connect(i)

    def _kill_stalled(self) -> None:
        """Kill (for a Ray restart) every actor that answered none of its requests for ``stall_timeout_s``;
        its failing requests then take the usual failure path (partial episodes discarded, reconnect)."""
        if self.stall_timeout_s is None:
            return
        now = time.monotonic()
        for i, at in enumerate(self._answered_at):
            if not self.alive[i] or now - at <= self.stall_timeout_s:
                continue
            refs = [r for r, (_, j) in self._pending.items() if j == i]
            if not refs or self._ray.wait(refs, num_returns=1, timeout=0)[0]:  # idle, or answered but not yet handled
                continue
            warnings.warn(f"actor {i} ({self.name}-actor-{i}) answered no request for {now - at:.0f} s "
                          f"(stall_timeout_s={self.stall_timeout_s:g}, stuck in env.step?); killing it for a restart",
                          RuntimeWarning, stacklevel=2)
            self._answered_at[i] = now  # one kill per stall period while Ray restarts it
            self.assembler.discard_actor(i)
            self._ray.kill(self.actors[i], no_restart=False)

    # ------------------------------------------------------------------ storing and training

    def _consume(self, i: int, chunk: dict[str, Any]) -> bool:
        callback = self._callback
        if len(chunk["policy_version"]):
            self.actor_versions[i] = int(chunk["policy_version"][-1])
        episodes = self.assembler.add(i, chunk)
        callback.on_rollout_start()
        for rows in episodes:  # all of them, even after a callback asked to stop: whole episodes only
            self.history.append({"actor": i, "incarnation": chunk["incarnation"], "length": len(rows),
                                 "episode": int(rows[0][0]["episode"][rows[0][1]])})
            for src, r in rows:
                self._store(src, r)
        self._record()
        callback.on_rollout_end()
        if self._stop:
            return False
        if episodes and self.broadcast_on_episode_end:
            self._maybe_broadcast(only=i)
        if self.updates == "utd":
            self._train_utd(sum(len(rows) for rows in episodes), len(episodes))
        return True

    def _store(self, chunk: dict[str, Any], r: int) -> None:
        model = self.model
        obs, next_obs = _row(chunk["obs"], r), _row(chunk["next_obs"], r)
        transposer = unwrap_vec_wrapper(model.env, VecTransposeImage)
        if transposer is not None:
            obs, next_obs = transposer.transpose_observations(obs), transposer.transpose_observations(next_obs)
        done = bool(chunk["dones"][r])
        info = dict(chunk["infos"][r])
        if done:
            info["terminal_observation"] = _item(next_obs, 0)
        dones = np.array([done])
        rewards = chunk["rewards"][r : r + 1]
        buffer_actions = chunk["buffer_actions"][r : r + 1]
        infos = [info]
        model.num_timesteps += 1
        if not self._stop:  # SB3 stops at the step a callback refuses; we finish its episode, without callbacks
            self._callback.update_locals({"infos": infos, "dones": dones, "rewards": rewards, "new_obs": next_obs,
                                          "buffer_actions": buffer_actions, "actor": chunk["actor"]})
            self._stop = not self._callback.on_step()
        model._update_info_buffer(infos, dones)
        model._last_obs = obs
        # SB3's path (InterventionMixin stores executed actions for RLPD / HILSAC / with_interventions).
        model._store_transition(model.replay_buffer, buffer_actions, next_obs, rewards, dones, infos)
        model._update_current_progress_remaining(model.num_timesteps, self._total)
        model._on_step()
        if done:
            model._episode_num += 1
            if model.action_noise is not None:
                model.action_noise.reset()
            if self._log_interval is not None and model._episode_num % self._log_interval == 0:
                model.dump_logs()

    def _past_learning_starts(self) -> bool:
        return self.model.num_timesteps > 0 and self.model.num_timesteps > self.model.learning_starts

    def _train_utd(self, n_steps: int, n_episodes: int) -> None:
        model = self.model
        freq = model.train_freq
        self._steps_since_train += n_steps
        self._episodes_since_train += n_episodes
        unit_count = self._steps_since_train if freq.unit == TrainFrequencyUnit.STEP else self._episodes_since_train
        while unit_count >= freq.frequency:
            unit_count -= freq.frequency
            rollout_steps = self._steps_since_train if freq.unit == TrainFrequencyUnit.EPISODE else freq.frequency
            if self._past_learning_starts():
                gradient_steps = model.gradient_steps if model.gradient_steps >= 0 else rollout_steps
                if gradient_steps > 0:
                    model.train(batch_size=model.batch_size, gradient_steps=gradient_steps)
            if freq.unit == TrainFrequencyUnit.STEP:
                self._steps_since_train -= freq.frequency
            else:
                self._episodes_since_train, self._steps_since_train = unit_count, 0

    def _record(self) -> None:
        logger, s = self.model.logger, self.stats()
        for key in ("policy_version", "actors_alive", "actor_restarts", "discarded_steps", "staged_steps",
                    "inflight_requests"):
            logger.record(f"distributed/{key}", s[key])
        seen = [v for v, ok in zip(self.actor_versions, self.alive) if ok and v >= 0]
        if seen:
            logger.record("distributed/actor_policy_version_min", min(seen))
        elapsed = time.perf_counter() - self._start_time
        if elapsed > 0:
            logger.record("distributed/env_steps_per_s", (self.model.num_timesteps - self._start_steps) / elapsed)

    # ------------------------------------------------------------------ weights and checkpoints

    def _snapshot(self) -> None:
        """A new weights version when the model trained since the last one (CPU tensors, one ray.put)."""
        updates = int(getattr(self.model, "_n_updates", 0))
        if self._weights_ref is not None and updates == self._snapshot_updates:
            return
        state = {k: v.detach().to("cpu", copy=True) for k, v in acting_module(self.model.policy).state_dict().items()}
        if self._weights_ref is not None:
            self.policy_version += 1
        self._weights_ref = self._ray.put(state)
        self._snapshot_updates = updates

    def _push(self, i: int) -> None:
        self._snapshot()
        if self.alive[i] and self._sent_version[i] < self.policy_version:
            self._submit(i, "weights", self.actors[i].set_weights.remote(self._weights_ref, self.policy_version))
            self._sent_version[i] = self.policy_version

    def _maybe_broadcast(self, only: int | None = None) -> None:
        if only is not None:
            self._push(only)
            return
        if self.broadcast_period_s is None or time.monotonic() - self._last_broadcast < self.broadcast_period_s:
            return
        self._last_broadcast = time.monotonic()
        for i in range(len(self.actors)):
            if not self._connecting(i):
                self._push(i)

    def _maybe_checkpoint(self) -> None:
        if self.checkpoint_path is None or self.checkpoint_every is None:
            return
        if self.model.num_timesteps // self.checkpoint_every > self._last_checkpoint // self.checkpoint_every:
            self.save()
            self._last_checkpoint = self.model.num_timesteps


def learn_distributed(model: OffPolicyAlgorithm, env_factories: Sequence[EnvFactory | Sequence[EnvFactory]],
                      total_timesteps: int, callback: MaybeCallback = None, log_interval: int | None = 4,
                      reset_num_timesteps: bool = True, progress_bar: bool = False, **trainer_kwargs: Any):
    """Train ``model`` with one Ray actor per entry of ``env_factories``; returns the model.

    ``trainer_kwargs`` go to :class:`DistributedTrainer`; the actors are stopped at the end.
    """
    trainer = DistributedTrainer(model, env_factories, **trainer_kwargs)
    try:
        return trainer.learn(total_timesteps, callback=callback, log_interval=log_interval,
                             reset_num_timesteps=reset_num_timesteps, progress_bar=progress_bar)
    finally:
        trainer.close()


__all__ = ["DistributedTrainer", "UPDATE_MODES", "learn_distributed"]
