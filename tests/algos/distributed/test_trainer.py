"""Distributed training on a local Ray instance (2 CPUs): routing, weight broadcast, actor restarts,
learner restarts, and clear errors for bad addresses and version mismatches."""

from __future__ import annotations

import functools
from collections import defaultdict

import cloudpickle
import numpy as np
import pytest
import torch as th
from stable_baselines3 import DQN, TD3
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.noise import NormalActionNoise

from share_rl_algos import HILSAC, RLPD, DemoOnlineReplayBuffer
from share_rl_algos.common.callbacks import TaskMetricsCallback
from share_rl_algos.common.interventions import executed_buffer_actions
from share_rl_algos.distributed import (ClusterUnreachableError, DistributedTrainer, ProtocolMismatchError,
                                        RolloutActor, connect, learn_distributed)
from share_rl_algos.distributed import trainer as trainer_module
from share_rl_algos.distributed.protocol import handshake_info
from tests.algos.distributed import fakes

ray = pytest.importorskip("ray")
cloudpickle.register_pickle_by_value(fakes)  # actor processes get the fake env by value

LENGTH = 23  # episode length of the fake env (not a multiple of the chunk size)


@pytest.fixture(scope="module", autouse=True)
def local_ray():
    threads = th.get_num_threads()
    th.set_num_threads(1)  # the learner shares 2 cores with 2 actors
    connect(num_cpus=2)
    yield
    ray.shutdown()
    th.set_num_threads(threads)


def factories(n: int = 2, step_sleep_s: float = 0.0, reuse_obs: bool = False) -> list:
    return [functools.partial(fakes.tagged_env, float(i), LENGTH, step_sleep_s, reuse_obs) for i in range(n)]


def make_model(routing: str = "online+demo", learning_starts: int = 10_000, algo=RLPD, **kwargs):
    env = fakes.TaggedEnv(-1.0, LENGTH)
    kwargs.setdefault("gradient_steps", 1)
    return algo("MlpPolicy", env, buffer_size=20_000, learning_starts=learning_starts, batch_size=32, seed=0,
                replay_buffer_class=DemoOnlineReplayBuffer, policy_kwargs={"net_arch": [32, 32]},
                replay_buffer_kwargs={"intervention_routing": routing, "demo_buffer_size": 20_000}, **kwargs)


def stored(buffer) -> tuple[np.ndarray, np.ndarray]:
    """Observations (tag, uid, t) and actions of an inner SB3 buffer."""
    n = buffer.size()
    return buffer.observations[:n, 0], buffer.actions[:n, 0]


def episodes_in(obs: np.ndarray) -> dict[tuple[float, float], list[int]]:
    groups: dict = defaultdict(list)
    for tag, uid, t in obs:
        groups[(float(tag), float(uid))].append(int(t))
    return groups


class UntilEachActorSent(BaseCallback):
    """Stop once every actor's episodes were committed ``episodes`` times (speed-independent)."""

    def __init__(self, trainer: DistributedTrainer, episodes: int) -> None:
        super().__init__()
        self.trainer, self.episodes = trainer, episodes

    def _on_step(self) -> bool:
        counts = [sum(h["actor"] == i for h in self.trainer.history) for i in range(len(self.trainer.factories))]
        return min(counts) < self.episodes


@pytest.mark.parametrize("routing", ["online", "online+demo", "demo"])
def test_two_actors_fill_the_buffers_with_whole_episodes_and_routing(routing) -> None:
    model = make_model(routing)
    trainer = DistributedTrainer(model, factories(), chunk_steps=5, name=f"routing-{routing.replace('+', '-')}",
                                 actor_num_cpus=0.5)
    try:
        trainer.learn(50_000, callback=UntilEachActorSent(trainer, episodes=3))
    finally:
        trainer.close()
    buf = model.replay_buffer
    n = model.num_timesteps
    assert n < 50_000 and n % LENGTH == 0, "only whole episodes are stored"
    online_obs, online_act = stored(buf.online)
    demo_obs, demo_act = stored(buf.demo)
    intervened = lambda obs: obs[:, 2] % 3 == 1  # noqa: E731 - the fake operator's steps
    expected_interventions = n // LENGTH * sum(1 for t in range(LENGTH) if t % 3 == 1)
    assert buf.routed["interventions"] == expected_interventions
    if routing == "online":
        assert len(online_obs) == n and len(demo_obs) == 0
    elif routing == "online+demo":
        assert len(online_obs) == n and len(demo_obs) == expected_interventions
    else:
        assert len(online_obs) == n - expected_interventions and len(demo_obs) == expected_interventions
        assert not intervened(online_obs).any()
    assert intervened(demo_obs).all()
    # every episode is complete (t = 0..LENGTH-1) in the union of the buffers, and both actors sent some
    groups = episodes_in(online_obs if routing != "demo" else np.concatenate([online_obs, demo_obs]))
    assert all(sorted(ts) == list(range(LENGTH)) for ts in groups.values())
    assert {tag for tag, _ in groups} == {0.0, 1.0}
    # intervened steps store the executed action, converted exactly as InterventionMixin does
    want = executed_buffer_actions(model.policy.scale_action, np.zeros((1, 1), np.float32),
                                   [{"executed_action": np.array([fakes.EXECUTED])}])[0, 0]
    assert want == pytest.approx(0.75)
    np.testing.assert_allclose(demo_act, want)
    online_intervened = online_act[intervened(online_obs)]
    np.testing.assert_allclose(online_intervened, want)
    assert np.abs(online_act).max() <= 1.0


class VersionSpy(BaseCallback):
    """Records the policy version stamped in each step's info (what the actor acted with)."""

    def __init__(self) -> None:
        super().__init__()
        self.versions: list[int] = []

    def _on_step(self) -> bool:
        self.versions.extend(int(info["policy_version"]) for info in self.locals["infos"])
        return True


def test_weight_broadcast_reaches_actors_and_logs(tmp_path) -> None:
    model = make_model("online+demo", learning_starts=50, algo=HILSAC)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    spy, metrics = VersionSpy(), TaskMetricsCallback()
    trainer = DistributedTrainer(model, factories(), chunk_steps=5, broadcast_period_s=0.2, name="broadcast",
                                 actor_num_cpus=0.5)
    before = [p.detach().clone() for p in model.policy.parameters()]
    try:
        trainer.learn(400, callback=[spy, metrics], log_interval=2)
        actor_stats = [ray.get(a.stats.remote()) for a in trainer.actors]
    finally:
        trainer.close()
    assert trainer.policy_version > 0
    assert spy.versions[0] == 0 and max(spy.versions) > 0
    assert all(b >= a for a, b in zip(spy.versions[:LENGTH], spy.versions[1:LENGTH])), "versions never go back within an episode"
    assert all(0 < s["policy_version"] <= trainer.policy_version for s in actor_stats)
    # training changed the learner's weights (the critic: the fake obs, uids up to 2**24, saturate the actor)
    assert model._n_updates > 0 and any(not th.equal(b, p) for b, p in zip(before, model.policy.parameters()))
    log = (tmp_path / "progress.csv").read_text().splitlines()[0].split(",")
    for key in ("distributed/policy_version", "distributed/actor_policy_version_min", "rollout/success_rate",
                "rollout/intervention_rate", "rollout/cycle_time_s", "train/critic_loss", "time/episodes"):
        assert key in log
    assert len(metrics.episodes) == model.num_timesteps // LENGTH
    assert all(e["intervention_rate"] == pytest.approx(sum(t % 3 == 1 for t in range(LENGTH)) / LENGTH)
               for e in metrics.episodes)


def restarted_and_committed(trainer: DistributedTrainer, i: int) -> bool:
    """Actor ``i`` was restarted and its new incarnation committed an episode."""
    last = trainer.incarnations[i][-1]
    return len(trainer.incarnations[i]) > 1 and any(h["actor"] == i and h["incarnation"] == last for h in trainer.history)


class KillActor0(BaseCallback):
    """Kill actor 0's process mid-episode once; stop when its restarted incarnation committed an episode."""

    def __init__(self, trainer: DistributedTrainer) -> None:
        super().__init__()
        self.trainer, self.killed_at = trainer, None

    def _on_step(self) -> bool:
        t = self.trainer
        # early in an episode: the <= 2 chunks in flight (10 steps) cannot complete it, so it must be lost
        if self.killed_at is None and self.num_timesteps > 50 and 0 < t.assembler.staged_steps(0) <= 5:
            self.killed_at = self.num_timesteps
            self.staged_at_kill = t.assembler.staged_steps(0)
            ray.kill(t.actors[0], no_restart=False)
        return not restarted_and_committed(t, 0)


def test_killed_actor_restarts_and_no_partial_episode_is_stored() -> None:
    model = make_model("online")
    trainer = DistributedTrainer(model, factories(step_sleep_s=0.002), chunk_steps=5, name="kill",
                                 actor_num_cpus=0.5)
    kill = KillActor0(trainer)
    try:
        trainer.learn(30_000, callback=kill)  # the callback stops it
        stats = trainer.stats()
    finally:
        trainer.close()
    assert kill.killed_at is not None and model.num_timesteps < 30_000, "actor 0 never came back"
    assert stats["actor_restarts"] == 1 and stats["actors_alive"] == 2 and stats["actor_failures"] >= 1
    assert stats["discarded_steps"] >= kill.staged_at_kill > 0
    # counts agree: committed steps == env steps counted == transitions in the buffer
    assert stats["committed_steps"] == model.num_timesteps == model.replay_buffer.online_size
    groups = episodes_in(stored(model.replay_buffer.online)[0])
    assert all(sorted(ts) == list(range(LENGTH)) for ts in groups.values()), "a partial episode was stored"
    incarnations = {h["incarnation"] for h in trainer.history if h["actor"] == 0}
    assert incarnations == set(trainer.incarnations[0]) and len(incarnations) == 2
    assert all(h["length"] == LENGTH for h in trainer.history)


class UntilActor0Restarted(BaseCallback):
    def __init__(self, trainer: DistributedTrainer) -> None:
        super().__init__()
        self.trainer = trainer

    def _on_step(self) -> bool:
        return not restarted_and_committed(self.trainer, 0)


def test_actor_stuck_in_step_is_killed_and_restarted(tmp_path) -> None:
    marker = tmp_path / "hung"
    model = make_model("online")
    stuck = [functools.partial(fakes.tagged_env, 0.0, LENGTH, 0.002, False, str(marker)),
             functools.partial(fakes.tagged_env, 1.0, LENGTH, 0.002)]
    trainer = DistributedTrainer(model, stuck, chunk_steps=5, name="stall", actor_num_cpus=0.5, stall_timeout_s=2.0)
    try:
        with pytest.warns(RuntimeWarning, match="actor 0 .*answered no request.*killing it"):
            trainer.learn(30_000, callback=UntilActor0Restarted(trainer))
        stats = trainer.stats()
    finally:
        trainer.close()
    assert marker.exists(), "the fake env never hung: the test did not test the stall path"
    assert model.num_timesteps < 30_000, "the stuck actor never came back"
    assert stats["actor_restarts"] == 1 and stats["actors_alive"] == 2 and stats["discarded_steps"] >= 5
    groups = episodes_in(stored(model.replay_buffer.online)[0])
    assert all(sorted(ts) == list(range(LENGTH)) for ts in groups.values()), "the stuck episode was stored in part"
    assert stats["committed_steps"] == model.num_timesteps == model.replay_buffer.online_size


def test_learner_restart_resumes_from_checkpoint_and_actors_reconnect(tmp_path) -> None:
    model = make_model("online+demo", learning_starts=40, gradient_steps=1)
    first = DistributedTrainer(model, factories(), chunk_steps=5, name="resume", checkpoint_path=tmp_path,
                               checkpoint_every=50, actor_num_cpus=0.5)
    first.learn(120)
    pids = [ray.get(a.stats.remote())["pid"] for a in first.actors]
    handles = list(first.actors)  # keep the actors referenced while no learner holds them
    saved = (model.num_timesteps, model.replay_buffer.online_size, model.replay_buffer.demo_size,
             first.policy_version)
    first.close(kill_actors=False)  # the learner "dies"; its actors live on

    env = fakes.TaggedEnv(-1.0, LENGTH)
    second, state = DistributedTrainer.from_checkpoint(RLPD, tmp_path, env, factories(), chunk_steps=5,
                                                       name="resume", actor_num_cpus=0.5)
    try:
        resumed = second.model
        assert (resumed.num_timesteps, resumed.replay_buffer.online_size, resumed.replay_buffer.demo_size,
                state["policy_version"]) == saved
        second.learn(60, reset_num_timesteps=False)
        stats = [ray.get(a.stats.remote()) for a in second.actors]
    finally:
        second.close()
    assert [s["pid"] for s in stats] == pids, "the same actor processes reconnected"
    assert all(s["session"] == 2 for s in stats)
    assert resumed.num_timesteps >= saved[0] + 60 and resumed.replay_buffer.online_size == resumed.num_timesteps
    assert saved[3] > 0 and second.policy_version > saved[3], "the version counter continues past the checkpoint's"
    # the counters continue too: the same incarnations (no restart), committed steps of both runs
    assert second.incarnations == first.incarnations and second.stats()["actor_restarts"] == 0
    assert second.stats()["committed_steps"] == resumed.num_timesteps
    groups = episodes_in(stored(resumed.replay_buffer.online)[0])
    assert all(sorted(ts) == list(range(LENGTH)) for ts in groups.values())
    del handles


@pytest.fixture(scope="module")
def online_buffer(local_ray):
    """The online buffer after two actors, whose envs reuse their observation arrays, sent 2 episodes each."""
    model = make_model("online")
    trainer = DistributedTrainer(model, factories(reuse_obs=True), chunk_steps=5, name="buffer", actor_num_cpus=0.5)
    try:
        trainer.learn(50_000, callback=UntilEachActorSent(trainer, episodes=2))
    finally:
        trainer.close()
    return model.replay_buffer.online


def test_truncated_episodes_are_stored_as_timeouts_not_terminals(online_buffer) -> None:
    n = online_buffer.size()
    obs = online_buffer.observations[:n, 0]
    last = obs[:, 2] == LENGTH - 1
    truncated = last & (obs[:, 1] % 2 == 1)  # the fake env truncates odd uids
    assert truncated.any() and (last & ~truncated).any(), "both episode ends occurred"
    np.testing.assert_array_equal(online_buffer.timeouts[:n, 0], truncated)
    # what the TD target sees: terminal only where the env terminated
    dones = online_buffer._get_samples(np.arange(n)).dones.cpu().numpy()[:, 0]
    np.testing.assert_array_equal(dones, last & ~truncated)


def test_next_obs_is_the_following_obs_within_an_episode(online_buffer) -> None:
    n = online_buffer.size()
    obs, next_obs = online_buffer.observations[:n, 0], online_buffer.next_observations[:n, 0]
    row = {tuple(o): r for r, o in enumerate(obs)}
    assert len(row) == n, "every (tag, uid, t) is stored once"
    following = [r for r, (_, _, t) in enumerate(obs) if t < LENGTH - 1]
    assert len(following) == n - n // LENGTH
    for r in following:
        tag, uid, t = obs[r]
        np.testing.assert_array_equal(next_obs[r], obs[row[(tag, uid, t + 1)]])
    np.testing.assert_array_equal(next_obs[obs[:, 2] == LENGTH - 1, 2], LENGTH)  # the terminal observations


def test_multi_env_actor_with_small_chunks_steps_every_env() -> None:
    model = make_model()
    actor = RolloutActor([functools.partial(fakes.tagged_env, float(j), LENGTH) for j in range(3)], model.policy)
    actor.connect(handshake_info(), model.observation_space, model.action_space)
    chunks = [actor.collect(2) for _ in range(3)]  # 6 steps, 2 per chunk, 3 envs
    actor.close()
    slots = np.concatenate([c["slot"] for c in chunks])
    assert sorted(slots.tolist()) == [0, 0, 1, 1, 2, 2]
    np.testing.assert_array_equal(np.concatenate([c["obs"][:, 0] for c in chunks]), slots)  # slot j is env j
    np.testing.assert_array_equal(np.concatenate([c["t"] for c in chunks]), [0, 0, 0, 1, 1, 1])


def test_actors_explore_with_the_models_action_noise() -> None:
    noise = NormalActionNoise(np.zeros(1), np.full(1, 0.3))
    model = TD3("MlpPolicy", fakes.TaggedEnv(-1.0, LENGTH), buffer_size=1_000, learning_starts=0, gradient_steps=0,
                action_noise=noise, policy_kwargs={"net_arch": [32, 32]}, seed=0)  # no training: fixed weights
    trainer = DistributedTrainer(model, factories(1), chunk_steps=5, name="noise", actor_num_cpus=0.5)
    try:
        trainer.learn(2 * LENGTH)
    finally:
        trainer.close()
    n = model.replay_buffer.size()
    obs, actions = model.replay_buffer.observations[:n, 0], model.replay_buffer.actions[:n, 0]
    greedy = model.policy.scale_action(model.predict(obs, deterministic=True)[0])[:, 0]
    taken = np.abs(actions - greedy)  # 0 without noise; clipping at +-1 may cancel it (the fake obs saturate tanh)
    assert n >= 2 * LENGTH and np.mean(taken > 1e-4) > 0.25 and taken.max() > 0.1, "the actors added no action noise"


def test_unreachable_address_names_the_address_and_the_fix() -> None:
    with pytest.raises(ClusterUnreachableError, match=r"127\.0\.0\.1:1.*ray start --head"):
        connect("127.0.0.1:1")
    with pytest.raises(ValueError, match="host:port"):
        connect("no-port-here")


def test_version_mismatch_is_a_clear_error(monkeypatch) -> None:
    real = trainer_module.handshake_info
    monkeypatch.setattr(trainer_module, "handshake_info", lambda: {**real(), "version": "0.0.0-old"})
    trainer = DistributedTrainer(make_model(), factories(1), name="mismatch", actor_num_cpus=0.5)
    with pytest.raises(ProtocolMismatchError, match=r"learner has share-rl 0\.0\.0-old.*actor has share-rl"):
        trainer.start()
    assert trainer.actors == [], "the actors were stopped"


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="one actor"):
        DistributedTrainer(make_model(), [])
    with pytest.raises(ValueError, match="updates"):
        DistributedTrainer(make_model(), factories(1), updates="sometimes")
    with pytest.raises(TypeError, match=r"DQN explores in model\.predict"):
        DistributedTrainer(DQN("MlpPolicy", "CartPole-v1", buffer_size=100, learning_starts=0), factories(1))


def test_learn_distributed_async_updates_and_stops_its_actors() -> None:
    model = make_model("online+demo", learning_starts=30)
    assert learn_distributed(model, factories(1), 100, updates="async", name="async", actor_num_cpus=0.5) is model
    assert model.num_timesteps >= 100 and model._n_updates > 0
    with pytest.raises(ValueError):
        ray.get_actor("async-actor-0")
