"""The paper's baselines, built with the same observation pipeline as SHaRe-RL.

| name | env | algorithm | demos | interventions | reward |
| --- | --- | --- | --- | --- | --- |
| ``SAC_dense`` | 6-DoF | SB3 SAC | no | no | dense |
| ``PPO`` | AMP | SB3 PPO | no | no | sparse |
| ``HIL-SERL`` | 6-DoF | RLPD, ``hil-serl`` preset | yes | yes | sparse |
| ``SHaRe-RL`` | AMP | RLPD + Q-filtered BC term | yes | yes | sparse |
| ``SHaRe-BC`` | AMP | ShareBC | yes | yes | - |

``make_env(name, ...)`` builds the env, ``make_baseline(name, env, ...)`` the model; demos are loaded by the caller with
:func:`share_rl_algos.common.demos.load_demonstrations` (encode images first when vision is on).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.monitor import Monitor

from share_rl_algos.bc.share_bc import ShareBC
from share_rl_algos.common.buffers import DemoOnlineReplayBuffer, inner_buffer_class
from share_rl_algos.rlpd.rlpd import RLPD
from share_rl_algos.vision.features import EncodedImageWrapper, SpatialEmbeddingExtractor

#: Each baseline's env, algorithm and algorithm defaults (``kwargs``; a caller's arguments override them).
BASELINES = {
    "SAC_dense": dict(env="6DoF", algo="sac", demos=False, interventions=False, reward="dense", kwargs={}),
    "PPO": dict(env="AMP", algo="ppo", demos=False, interventions=False, reward="sparse", kwargs={}),
    "HIL-SERL": dict(env="6DoF", algo="rlpd", demos=True, interventions=True, reward="sparse",
                     kwargs={"preset": "hil-serl"}),
    # SHaRe-RL: the authors' RLPD preset with a BC term, Q-filtered (100 +- 0 % against 55 +- 25 % for the
    # plain BC term at equal wall time, benchmarks/results/share_rl_variants.json), the temperature
    # auto-tuned from 0.01 and capped at 0.2. Uncapped it only grows (the BC term holds the entropy below
    # its target) and the training policy fails once it passes 0.4-0.6; docs/notes.md ("Temperature and
    # discount") gives the runs the choice rests on. The actor's pre-squash standard deviation is bounded at 1
    # (SB3: 7.4): the BC term's NLL widens it on x, where the operator's demos mix 0 and full speed, and the
    # sampled x then drifts and draws corrections that never fade (docs/notes.md, "The intervention rate").
    "SHaRe-RL": dict(env="AMP", algo="rlpd", demos=True, interventions=True, reward="sparse",
                     kwargs={"bc_coef": 1.0, "bc_q_filter": True, "ent_coef": "auto_0.01", "ent_coef_max": 0.2,
                             "policy_kwargs": {"log_std_max": 0.0}}),
    "SHaRe-BC": dict(env="AMP", algo="bc", demos=True, interventions=True, reward="sparse", kwargs={}),
}


def make_env(name: str, vision: bool = True, connector: str = "handd", training: bool = True, seed: int = 0,
             encoder=None, interventions: bool | None = None, image_shifts: int = 0, version: int | None = None,
             **env_kwargs: Any) -> gym.Env:
    """The env a baseline trains on (interventions only while training).

    :param interventions: override the baseline's default (ablations such as SHaRe-RL without
        interventions); never applied when ``training`` is false.
    :param image_shifts: shifted copies of each frame encoded for random-shift augmentation
        (:class:`~share_rl_algos.vision.EncodedImageWrapper`), in a training env only: outside gradient
        steps the policy reads the unshifted map, and SB3's ``predict`` takes the keys an observation has,
        so an evaluation env (``training=False``) encodes the frame alone (a third of the encoder's cost
        at ``image_shifts=2``).
    :param version: the env version (``None`` = the newest; a finished run's own, to evaluate it again).
    """
    from share_rl_envs.hil import InterventionWrapper, ScriptedOperator
    from share_rl_envs.hil.operators import CORRECTIVE_OPERATOR_KWARGS, CORRECTIVE_OPERATOR_VERSION

    spec = _spec(name)
    if interventions is None:
        interventions = spec["interventions"]
    env = gym.make(f"share_rl_envs:{env_id(name, connector, version)}", vision=vision, reward=spec["reward"],
                   **env_kwargs)
    if training and interventions:
        # the version a run records (share_rl.harness.train.run_inputs) is the one that corrects it
        env = InterventionWrapper(env, ScriptedOperator("corrective", seed=seed,
                                                        **CORRECTIVE_OPERATOR_KWARGS[CORRECTIVE_OPERATOR_VERSION]))
    if vision:
        env = EncodedImageWrapper(env, encoder, image_shifts=image_shifts if training else 0, seed=seed)
    return Monitor(env)


def env_id(name: str, connector: str = "handd", version: int | None = None) -> str:
    """The registered id of baseline ``name``'s env (the newest version, e.g. ``ShareRL/HanDD-AMP-v3``)."""
    from share_rl_envs.registration import env_id as task_env_id

    return task_env_id(connector, _spec(name)["env"], version=version)


def merge_kwargs(defaults: dict, overrides: dict) -> dict:
    """Algorithm keyword arguments ``overrides`` over ``defaults``; ``policy_kwargs`` are merged key by key, so a
    row that adds a policy setting keeps the learner's own (e.g. SHaRe-RL's ``log_std_max``)."""
    merged = {**defaults, **overrides}
    if "policy_kwargs" in defaults and "policy_kwargs" in overrides:
        merged["policy_kwargs"] = {**defaults["policy_kwargs"], **overrides["policy_kwargs"]}
    return merged


def make_baseline(name: str, env: gym.Env, seed: int = 0, buffer_size: int = 20_000, **kwargs: Any):
    """The model of baseline ``name`` on ``env`` (see the module table).

    :param kwargs: the algorithm's keyword arguments over the baseline's defaults (:func:`merge_kwargs`); a
        ``policy_kwargs`` entry adds to (or overrides) the policy's own (the spatial-embedding extractor).
    """
    spec = _spec(name)
    kwargs = merge_kwargs(spec["kwargs"], kwargs)
    policy_kwargs = {"features_extractor_class": SpatialEmbeddingExtractor, **kwargs.pop("policy_kwargs", {})}
    demo_buffer = dict(replay_buffer_class=DemoOnlineReplayBuffer,
                       replay_buffer_kwargs={"demo_ratio": 0.5, "intervention_routing": "online+demo"})
    if spec["algo"] == "sac":
        # the shifted maps drawn at sampling time, as in the demo/online buffer of the other off-policy rows
        kwargs.setdefault("replay_buffer_class", inner_buffer_class(env.observation_space))
        return SAC("MultiInputPolicy", env, seed=seed, buffer_size=buffer_size, policy_kwargs=policy_kwargs, **kwargs)
    if spec["algo"] == "ppo":
        return PPO("MultiInputPolicy", env, seed=seed, policy_kwargs=policy_kwargs, **kwargs)
    if spec["algo"] == "rlpd":
        return RLPD("MultiInputPolicy", env, seed=seed, buffer_size=buffer_size, policy_kwargs=policy_kwargs,
                    **demo_buffer, **kwargs)
    return ShareBC("MultiInputPolicy", env, seed=seed, buffer_size=buffer_size, policy_kwargs=policy_kwargs, **kwargs)


#: The model attributes a run record keeps as ``algorithm`` (those the algorithm has).
RECORDED_SETTINGS = ("preset", "gamma", "tau", "batch_size", "gradient_steps", "ent_coef", "ent_coef_max",
                     "target_entropy", "n_critics", "critic_subset", "bc_coef", "bc_q_filter", "bc_loss", "n_steps")


#: The policy attributes a run record keeps in ``algorithm`` too (those the policy has).
RECORDED_POLICY_SETTINGS = ("log_std_max",)


def learner_settings(model: BaseAlgorithm) -> dict:
    """The hyper-parameters ``model`` trains with, presets resolved: what a run records as its ``algorithm`` and what
    a resumed checkpoint is compared on (a row's ``algo_kwargs`` leave the presets' values out)."""
    settings = {}
    for owner, keys in ((model, RECORDED_SETTINGS), (getattr(model, "policy", None), RECORDED_POLICY_SETTINGS)):
        for key in keys:
            value = getattr(owner, key, None)
            if isinstance(value, (np.integer, np.floating, np.bool_)):
                value = value.item()
            if isinstance(value, (str, int, float, bool)) or value is None and hasattr(owner, key):
                settings[key] = value
    return settings


def settings_changes(stored: dict, now: dict) -> dict:
    """The keys of ``now`` whose value differs from ``stored``'s, as ``{key: (stored value, value now)}``."""
    return {k: (stored.get(k), v) for k, v in now.items() if stored.get(k) != v}


def describe_changes(changes: dict) -> str:
    """``"k: trained with a, now b; ..."``: how a refused resume names what changed (:func:`settings_changes`)."""
    return "; ".join(f"{k}: trained with {a!r}, now {b!r}" for k, (a, b) in changes.items())


def baseline_class(name: str) -> type:
    """The algorithm class of baseline ``name`` (what :meth:`load` / checkpoint resume needs)."""
    return {"sac": SAC, "ppo": PPO, "rlpd": RLPD, "bc": ShareBC}[_spec(name)["algo"]]


def baseline_kwargs(name: str) -> dict:
    """Baseline ``name``'s algorithm defaults (what :func:`make_baseline` passes unless told otherwise)."""
    return dict(_spec(name)["kwargs"])


def _spec(name: str) -> dict:
    try:
        return BASELINES[name]
    except KeyError:
        raise ValueError(f"unknown baseline {name!r}; valid: {sorted(BASELINES)}") from None
