"""Load demonstration datasets (``share_rl_envs.hil.datasets``) into a model's demo buffer."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from share_rl_algos.common.buffers import DemoOnlineReplayBuffer


def load_demonstrations(model, dataset_id: str, root: str | Path, env=None) -> int:
    """Fill ``model.replay_buffer``'s demo half from a local dataset; returns the transitions added.

    :param model: an off-policy SB3 model built with ``replay_buffer_class=DemoOnlineReplayBuffer``.
    :param dataset_id: e.g. ``"sharerl/handd-amp/demos-v0"``.
    :param root: folder the dataset lives under.
    :param env: an env to validate the dataset against (spaces, env id); recommended.
    :raises TypeError: the model has another buffer class.
    """
    from share_rl_envs.hil.datasets import load_transitions

    buffer = model.replay_buffer
    if not isinstance(buffer, DemoOnlineReplayBuffer):
        raise TypeError("load_demonstrations needs replay_buffer_class=DemoOnlineReplayBuffer, got "
                        f"{type(buffer).__name__}")
    data = load_transitions(dataset_id, root, env)
    actions = np.clip(model.policy.scale_action(data.actions), -1.0, 1.0)
    return buffer.add_demo_transitions(data.observations, data.next_observations, actions, data.rewards,
                                       data.terminations, data.truncations)


def demo_root_for(env_id: str, runs: str | Path = "runs") -> Path:
    """Where :func:`load_scripted_demos` keeps an env's generated demos (one folder per env id)."""
    return Path(runs) / f"demos_{env_id.split('/')[-1]}"


def load_scripted_demos(model, env_id: str, root: str | Path, demos: int = 20, vision: bool = True,
                        encoder=None, image_shifts: int = 0, seed: int = 0) -> int:
    """The scripted expert's demonstrations of ``env_id`` into ``model``'s demo buffer.

    Generated under ``root`` on first use (``share_rl_envs.hil.generate``, ~10 s for 20), then
    loaded; frames are encoded with ``encoder`` as :class:`~share_rl_algos.vision.EncodedImageWrapper`
    does (with ``image_shifts`` shifted copies per frame, shifts drawn from ``seed``), or dropped when
    ``vision`` is false. Returns the transitions added.
    """
    from share_rl_algos.vision.features import encode_observations
    from share_rl_envs.hil.datasets import load_transitions
    from share_rl_envs.hil.generate import dataset_id_for, generate

    root = Path(root)
    dataset_id = dataset_id_for(env_id)
    if not (root / dataset_id).exists():
        generate(root, env_id, demos=demos, examples=20, seed=0)
    data = load_transitions(dataset_id, root)
    rng = np.random.default_rng(seed)

    def encode(obs: dict) -> dict:
        kept = {k: v for k, v in obs.items() if vision or k != "image"}
        return encode_observations(kept, encoder, image_shifts, rng=rng)

    actions = np.clip(model.policy.scale_action(np.asarray(data.actions, np.float32)), -1.0, 1.0)
    return model.replay_buffer.add_demo_transitions(encode(data.observations), encode(data.next_observations),
                                                    actions, data.rewards, data.terminations, data.truncations)
