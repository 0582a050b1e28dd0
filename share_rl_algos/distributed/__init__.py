"""Distributed actor-learner training on Ray: N rollout actors (simulated or real robots) feed one learner.

    from share_rl_algos.distributed import learn_distributed
    model = learn_distributed(model, [env_fn_0, env_fn_1], total_timesteps=20_000)   # local Ray

The learner is the SB3 off-policy model itself (RLPD, SAC, HILSAC, TD3, ...) in the driver
process, on its own device (a GPU when ``device="auto"`` finds one); each actor is a Ray actor
(:class:`~share_rl_algos.distributed.actor.RolloutActor`) owning one or more envs, with their
operator / :class:`~share_rl_envs.hil.InterventionWrapper`, and a CPU copy of the policy.

Transport
    Ray's object store: the learner calls ``actor.collect.remote(chunk_steps)``; the actor steps its
    envs and returns a chunk (stacked NumPy arrays + one info dict per step), each step tagged with
    the actor's incarnation, env slot, episode and step index (:mod:`.protocol`). The learner stores
    every transition through SB3's own ``_store_transition`` (so ``InterventionMixin`` stores
    executed actions and ``DemoOnlineReplayBuffer`` routes intervened steps exactly as in
    single-process training), counts ``num_timesteps``, calls the callbacks (``TaskMetricsCallback``
    logs the same ``rollout/*`` keys) and trains with the model's ``train_freq`` / ``gradient_steps``
    (``updates="utd"``) or continuously (``updates="async"``). Extra logger keys: ``distributed/*``.

Back-pressure: block, never drop
    Each actor has at most ``max_inflight`` requests queued (default 2); it steps only when asked,
    so a slow learner slows the actors down instead of growing a queue: at most
    ``n_actors * max_inflight * chunk_steps`` transitions wait in the object store. Nothing is dropped.

Fault tolerance: whole episodes only
    Actors run with Ray ``max_restarts`` (``max_actor_restarts``) and ``max_task_retries=0``. The
    learner stages steps per (actor, slot) and commits an episode to the replay buffer only when
    its last step arrives (:class:`~.assembler.EpisodeAssembler`). When an actor dies mid-episode,
    its staged steps are discarded (counted in ``distributed/discarded_steps``), Ray restarts the
    process (a new incarnation, fresh episodes), the learner handshakes again, pushes the weights and
    keeps training on the other actors meanwhile; an actor that answers no request for
    ``stall_timeout_s`` (stuck in ``env.step``) is killed and restarted the same way. The buffer
    never holds half an episode. Checkpoints
    (:func:`~share_rl_algos.common.callbacks.save_checkpoint`: model + both buffers + counters,
    atomic) are taken every ``checkpoint_every`` committed steps; a restarted learner
    (:meth:`DistributedTrainer.from_checkpoint`) resumes from the last one, and actors with the same
    ``name`` in the Ray namespace (``detached=True`` to outlive the learner process) reconnect:
    the handshake starts fresh episodes, so steps in flight to the old learner are lost, nothing
    committed before the checkpoint is.

Weight broadcast
    After training changed the weights, the learner puts one CPU copy of ``policy.actor``'s
    state dict in the object store (a new ``policy_version``) and sends it to every actor every
    ``broadcast_period_s`` (default 4 s, as the paper's code), and to an actor whose episode it
    just committed (``broadcast_on_episode_end``). Actors load weights between chunks, never
    mid-step, and stamp ``info["policy_version"]`` on every step (visible to callbacks and in
    ``distributed/actor_policy_version_min``).

Handshake and errors
    ``connect`` compares share-rl, protocol and Python versions and the env spaces of actor and
    learner (:class:`~.protocol.ProtocolMismatchError`, ``ValueError``); an unreachable ``address``
    raises :class:`~.cluster.ClusterUnreachableError` naming the address and the fix.

Ray is an optional dependency: ``pip install 'share-rl[distributed]'``. Local ``ray.init`` uses no
dashboard and no usage reporting (``RAY_USAGE_STATS_ENABLED=0``). Command line:
``python -m share_rl_algos.distributed.train --actors 2 --total-steps 6000`` (SHaRe-RL on HanDD-AMP).
"""

from share_rl_algos.distributed.actor import RolloutActor, env_factory
from share_rl_algos.distributed.assembler import EpisodeAssembler
from share_rl_algos.distributed.cluster import ClusterUnreachableError, connect
from share_rl_algos.distributed.protocol import PROTOCOL_VERSION, ProtocolMismatchError
from share_rl_algos.distributed.trainer import DistributedTrainer, learn_distributed

__all__ = ["PROTOCOL_VERSION", "ClusterUnreachableError", "DistributedTrainer", "EpisodeAssembler",
           "ProtocolMismatchError", "RolloutActor", "connect", "env_factory", "learn_distributed"]
