"""Load demonstration datasets (``share_rl_envs.hil.datasets``) into a model's demo buffer."""

from __future__ import annotations

import fcntl
from pathlib import Path

import gymnasium as gym
import numpy as np

from share_rl_algos.common.buffers import DemoOnlineReplayBuffer


def _encoded_image_wrapper(env):
    """The :class:`~share_rl_algos.vision.EncodedImageWrapper` in ``env``'s wrapper chain, or ``None``."""
    from share_rl_algos.vision.features import EncodedImageWrapper

    while isinstance(env, gym.Wrapper):
        if isinstance(env, EncodedImageWrapper):
            return env
        env = env.env
    return None


def _demo_buffer(model) -> DemoOnlineReplayBuffer:
    buffer = getattr(model, "replay_buffer", None)
    if not isinstance(buffer, DemoOnlineReplayBuffer):
        raise TypeError("loading demos needs a model built with replay_buffer_class=DemoOnlineReplayBuffer, got "
                        f"{type(buffer).__name__}")
    return buffer


def load_demonstrations(model, dataset_id: str, root: str | Path, env=None) -> int:
    """Fill ``model.replay_buffer``'s demo half from a local dataset; returns the transitions added.

    When ``env`` is (or wraps) an :class:`~share_rl_algos.vision.EncodedImageWrapper`, the dataset is
    checked against the raw env inside it and its images are encoded with that wrapper's encoder
    (and image shifts), so the demos match what the model sees online.

    :param model: an off-policy SB3 model built with ``replay_buffer_class=DemoOnlineReplayBuffer``.
    :param dataset_id: e.g. ``"sharerl/handd-amp/demos-v0"``.
    :param root: folder the dataset lives under.
    :param env: an env to validate the dataset against (spaces, env id); recommended.
    :raises TypeError: the model has another buffer class.
    :raises ValueError: the dataset does not match ``env`` or the model (the message says what to pass).
    """
    from share_rl_algos.vision.features import FEATURE_KEY
    from share_rl_envs.hil.datasets import load_transitions

    buffer = _demo_buffer(model)
    encoder = _encoded_image_wrapper(env) if env is not None else None
    data = load_transitions(dataset_id, root, encoder.env if encoder is not None else env)
    observations, next_observations = data.observations, data.next_observations
    if encoder is not None:
        observations, next_observations = encoder.encode_batch(observations), encoder.encode_batch(next_observations)
    elif isinstance(observations, dict) and "image" in observations and FEATURE_KEY in getattr(
            model.observation_space, "spaces", {}):
        raise ValueError(f"dataset {dataset_id!r} holds raw images but the model takes encoded {FEATURE_KEY!r}: pass "
                         "the EncodedImageWrapper env as env=..., or use load_scripted_demos(model, env_id, root, "
                         "encoder=...) with the wrapper's encoder")
    actions = np.clip(model.policy.scale_action(data.actions), -1.0, 1.0)
    return buffer.add_demo_transitions(observations, next_observations, actions, data.rewards,
                                       data.terminations, data.truncations)


def demo_root_for(env_id: str, runs: str | Path = "runs", variant: str | None = None) -> Path:
    """Where :func:`load_scripted_demos` keeps an env's generated demos (one folder per env id, and per
    ``variant`` of its arguments, e.g. another MP-Net: ``demos_<env name>_<variant>``)."""
    return Path(runs) / (f"demos_{env_id.split('/')[-1]}" + ("" if variant is None else f"_{variant}"))


def load_scripted_demos(model, env_id: str, root: str | Path, demos: int = 20, vision: bool = True,
                        encoder=None, image_shifts: int = 0, seed: int = 0, overwrite: bool = False,
                        env_kwargs: dict | None = None) -> int:
    """The scripted expert's demonstrations of ``env_id`` into ``model``'s demo buffer.

    Generated under ``root`` on first use (``share_rl_envs.hil.generate``, ~10 s for 20), then
    loaded; frames are encoded with ``encoder`` as :class:`~share_rl_algos.vision.EncodedImageWrapper`
    does (with ``image_shifts`` shifted copies per frame, shifts drawn from ``seed``), or dropped when
    ``vision`` is false. Returns the transitions added.

    :param model: an off-policy SB3 model built with ``replay_buffer_class=DemoOnlineReplayBuffer``.
    :param env_id: the env the demos are of.
    :param root: the demos' folder (see :func:`demo_root_for`).
    :param demos: how many demos; a stored dataset with another count is refused, not loaded.
    :param vision: keep the images (encoded); false drops them.
    :param encoder: the frozen image encoder (needed when the demos hold images and ``vision`` is true).
    :param image_shifts: shifted copies encoded per frame.
    :param seed: seed of the shifts' generator.
    :param overwrite: regenerate the demos under ``root`` even if a dataset is there.
    :param env_kwargs: arguments of ``env_id`` the demos are recorded with (e.g. ``net``: another
        MP-Net); give such demos a ``root`` of their own (:func:`demo_root_for`'s ``variant``).
    :raises ValueError: the stored dataset holds another number of demos or another env's, or images come
        without an ``encoder``.
    """
    from share_rl_algos.vision.features import encode_observations
    from share_rl_envs.hil.datasets import load_transitions
    from share_rl_envs.hil.generate import check_counts, dataset_id_for, generate

    demos, _ = check_counts(demos)
    buffer = _demo_buffer(model)
    root = Path(root)
    dataset_id = dataset_id_for(env_id)
    root.mkdir(parents=True, exist_ok=True)
    # Runs started together (share-rl table1 --jobs) share one demo folder: one generates, the others wait.
    with open(root / ".generate.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if overwrite or not (root / dataset_id).exists():
            generate(root, env_id, demos=demos, seed=0, env_kwargs=env_kwargs, overwrite=overwrite)
    raw = gym.make(env_id, **(env_kwargs or {}))  # checks the stored spaces and env id
    try:
        data = load_transitions(dataset_id, root, raw)
    finally:
        raw.close()
    stored = len(np.unique(data.episode_ids))
    if stored != demos:
        raise ValueError(f"{root / dataset_id} holds {stored} demos, not the {demos} asked for: pass demos={stored} "
                         f"to use them, or overwrite=True to regenerate {demos} (share-rl "
                         f"demos --out {root} --env {env_id} --demos {demos} --overwrite)")
    if vision and "image" in data.observations and encoder is None:
        raise ValueError("the demos hold images and vision=True: pass encoder=... (e.g. "
                         "share_rl_algos.vision.load_encoder()), or vision=False to drop them")
    rng = np.random.default_rng(seed)

    def encode(obs: dict) -> dict:
        kept = {k: v for k, v in obs.items() if vision or k != "image"}
        return encode_observations(kept, encoder, image_shifts, rng=rng)

    actions = np.clip(model.policy.scale_action(np.asarray(data.actions, np.float32)), -1.0, 1.0)
    return buffer.add_demo_transitions(encode(data.observations), encode(data.next_observations),
                                       actions, data.rewards, data.terminations, data.truncations)
