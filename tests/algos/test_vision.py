"""Vision: shipped encoder loads frozen, features are computed once and equal direct encoding, bad weights fail."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import share_rl_envs  # noqa: F401
from share_rl_algos import RLPD
from share_rl_algos.vision import EncodedImageWrapper, ResNet10, SpatialEmbeddingExtractor, load_encoder
from share_rl_algos.vision.features import FEATURE_KEY, SHIFTED_KEY, shift_images


def test_shipped_encoder_is_frozen_and_small() -> None:
    encoder = load_encoder()
    assert all(not p.requires_grad for p in encoder.parameters())
    assert sum(p.numel() for p in encoder.parameters()) < 1_000_000
    assert encoder(th.zeros(1, 3, 128, 128)).shape == (1, 128, 4, 4)


def test_cached_features_equal_direct_encoding() -> None:
    base = gym.make("ShareRL/HanDD-AMP-v3")
    env = EncodedImageWrapper(gym.make("ShareRL/HanDD-AMP-v3"))
    raw, _ = base.reset(seed=3)
    obs, _ = env.reset(seed=3)
    assert "image" not in obs and obs["image_features"].shape == (128, 4, 4)
    with th.no_grad():
        direct = env.encoder(th.as_tensor(raw["image"]).permute(2, 0, 1)[None])[0].numpy()
    # equal up to float32 summation order (the fused channels-last inference network vs the module)
    np.testing.assert_allclose(obs["image_features"], direct, rtol=1e-5, atol=1e-4)
    assert env.observation_space["image_features"].contains(obs["image_features"])


def test_encoder_stays_frozen_through_training() -> None:
    env = EncodedImageWrapper(gym.make("ShareRL/HanDD-AMP-v3"))
    before = {k: v.clone() for k, v in env.encoder.state_dict().items()}
    model = RLPD("MultiInputPolicy", env, buffer_size=200, learning_starts=10, batch_size=16, gradient_steps=1,
                 policy_kwargs={"features_extractor_class": SpatialEmbeddingExtractor})
    model.learn(30)
    for k, v in env.encoder.state_dict().items():
        th.testing.assert_close(v, before[k])
    # the spatial embedding head does train
    assert any(p.requires_grad for p in model.critic.features_extractor.parameters())


def test_bad_weights_fail_clearly(tmp_path) -> None:
    with pytest.raises(FileNotFoundError, match="pretrain"):
        load_encoder(tmp_path / "none.pt")
    th.save({"something": 1}, tmp_path / "bad.pt")
    with pytest.raises(ValueError, match="ResNet10 weights"):
        load_encoder(tmp_path / "bad.pt")
    good = ResNet10()
    th.save({"widths": [8, 8, 8, 8, 8], "state_dict": good.state_dict()}, tmp_path / "mismatch.pt")
    with pytest.raises(ValueError, match="ResNet10 weights"):
        load_encoder(tmp_path / "mismatch.pt")


def test_wrapper_needs_an_image() -> None:
    with pytest.raises(ValueError, match="'image' key"):
        EncodedImageWrapper(gym.make("ShareRL/HanDD-AMP-NoVision-v3"))


# --------------------------------------------------------------------------- random-shift augmentation

def test_shift_images_matches_an_edge_padded_reference() -> None:
    rng = np.random.default_rng(0)
    images = th.as_tensor(rng.integers(0, 255, (3, 3, 10, 12)), dtype=th.float32)
    shifts = th.tensor([[0, 0], [2, -3], [-4, 1]])
    out = shift_images(images, shifts)
    assert out.shape == images.shape
    for i, (dy, dx) in enumerate(shifts.tolist()):
        padded = np.pad(images[i].numpy(), ((0, 0), (4, 4), (4, 4)), mode="edge")
        expected = padded[:, 4 - dy:4 - dy + 10, 4 - dx:4 - dx + 12]
        np.testing.assert_array_equal(out[i].numpy(), expected)
    # content moves by +dy rows: pixel (y, x) of the input lands at (y + 2, x - 3)
    np.testing.assert_array_equal(out[1, :, 2 + 3, 5 - 3].numpy(), images[1, :, 3, 5].numpy())


def test_shifted_features_are_encodings_of_shifted_frames_and_leave_the_env_alone() -> None:
    plain = EncodedImageWrapper(gym.make("ShareRL/HanDD-AMP-v3"))
    shifted = EncodedImageWrapper(gym.make("ShareRL/HanDD-AMP-v3"), image_shifts=3, seed=1)
    obs_plain, _ = plain.reset(seed=4)
    obs, _ = shifted.reset(seed=4)
    assert shifted.observation_space.contains(obs) and obs[SHIFTED_KEY].shape == (3, 128, 4, 4)
    # the shifts have their own generator: the env's reset pose and the unshifted map are unchanged
    np.testing.assert_array_equal(obs["state"], obs_plain["state"])
    # (encoded in one batch with its shifted copies: equal up to float rounding of the batched convolutions)
    np.testing.assert_allclose(obs[FEATURE_KEY], obs_plain[FEATURE_KEY], atol=1e-4)
    assert not np.allclose(obs[SHIFTED_KEY][0], obs[FEATURE_KEY])
    # each shifted map is the encoding of the frame moved by one of the allowed shifts
    raw, _ = gym.make("ShareRL/HanDD-AMP-v3").reset(seed=4)
    frame = th.as_tensor(raw["image"]).permute(2, 0, 1)[None]
    with th.no_grad():
        candidates = {(dy, dx): shifted.encoder(shift_images(frame, th.tensor([[dy, dx]])))[0].numpy()
                      for dy in range(-4, 5) for dx in range(-4, 5)}
    for k in range(3):
        assert min(np.abs(m - obs[SHIFTED_KEY][k]).max() for m in candidates.values()) < 1e-4


def test_extractor_reads_a_random_shift_in_training_and_the_unshifted_map_otherwise() -> None:
    space = gym.spaces.Dict({"state": gym.spaces.Box(-1, 1, (4,)),
                             FEATURE_KEY: gym.spaces.Box(-np.inf, np.inf, (8, 4, 4)),
                             SHIFTED_KEY: gym.spaces.Box(-np.inf, np.inf, (2, 8, 4, 4))})
    extractor = SpatialEmbeddingExtractor(space, bottleneck=16)
    assert extractor.features_dim == 4 + 16  # the shifted maps are not flattened into the state
    th.manual_seed(0)
    obs = {k: th.randn(64, *s.shape) for k, s in space.spaces.items()}
    unshifted = {k: v for k, v in obs.items() if k != SHIFTED_KEY}
    extractor.eval()
    th.testing.assert_close(extractor(obs), extractor(unshifted))
    candidates = th.stack([extractor({**unshifted, FEATURE_KEY: m})
                           for m in [obs[FEATURE_KEY], obs[SHIFTED_KEY][:, 0], obs[SHIFTED_KEY][:, 1]]])
    extractor.train()
    out = extractor(obs)
    match = (out.unsqueeze(0) - candidates).abs().amax(-1) < 1e-5  # (3, B): which map each sample read
    assert bool((match.sum(0) == 1).all())
    assert bool(match.any(1).all())  # all three maps get picked across the batch


def test_a_seeded_reset_reseeds_the_shifts() -> None:
    # A resumed run resets its envs with new seeds; its shifts must not replay the first run's.
    raw, _ = gym.make("ShareRL/HanDD-AMP-v3").reset(seed=0)
    batch = {k: np.asarray(v)[None] for k, v in raw.items()}  # one fixed frame, shifted by each wrapper

    def shifts_after_reset(reset_seed: int) -> np.ndarray:
        env = EncodedImageWrapper(gym.make("ShareRL/HanDD-AMP-v3"), image_shifts=2, seed=0)
        env.reset(seed=reset_seed)
        return env.encode_batch(batch)[SHIFTED_KEY]

    np.testing.assert_array_equal(shifts_after_reset(7), shifts_after_reset(7))
    assert not np.array_equal(shifts_after_reset(7), shifts_after_reset(8))


def test_rlpd_trains_with_shifted_features_and_demos() -> None:
    from share_rl_algos import DemoOnlineReplayBuffer

    env = EncodedImageWrapper(gym.make("ShareRL/HanDD-AMP-v3"), image_shifts=1, seed=0)
    model = RLPD("MultiInputPolicy", env, buffer_size=300, learning_starts=10, batch_size=16, gradient_steps=1,
                 replay_buffer_class=DemoOnlineReplayBuffer,
                 policy_kwargs={"features_extractor_class": SpatialEmbeddingExtractor})
    raw_env = gym.make("ShareRL/HanDD-AMP-v3")
    frames = [raw_env.reset(seed=0)[0]] + [raw_env.step(raw_env.action_space.sample())[0] for _ in range(4)]
    batch = {k: np.stack([f[k] for f in frames]) for k in frames[0]}
    encoded = env.encode_batch(batch)  # how demo datasets get the wrapper's layout
    assert encoded[SHIFTED_KEY].shape == (5, 1, 128, 4, 4)
    obs = {k: v[:-1] for k, v in encoded.items()}
    nxt = {k: v[1:] for k, v in encoded.items()}
    model.replay_buffer.add_demo_transitions(obs, nxt, np.zeros((4, 3), np.float32), np.zeros(4), np.zeros(4),
                                             np.zeros(4))
    model.learn(20)
    batch = model.replay_buffer.sample(8)  # one map per row, drawn by the buffer (tests/algos/test_shifted_replay.py)
    assert batch.observations[FEATURE_KEY].shape == (8, 128, 4, 4) and SHIFTED_KEY not in batch.observations
    # evaluation envs encode no shifted copies (make_env, training=False): the policy acts on the map alone
    unshifted = {k: v for k, v in encoded.items() if k != SHIFTED_KEY}
    action, _ = model.predict({k: v[0] for k, v in unshifted.items()}, deterministic=True)
    with_shifts, _ = model.predict({k: v[0] for k, v in encoded.items()}, deterministic=True)
    np.testing.assert_array_equal(action, with_shifts)


def test_contrastive_loss_rewards_matching_views_and_views_stay_images() -> None:
    from share_rl_algos.vision.pretrain import augment, nt_xent

    th.manual_seed(0)
    z = th.randn(16, 8)
    assert nt_xent(z, z.clone()) < nt_xent(z, th.randn(16, 8))  # partners identical vs unrelated
    assert nt_xent(z, z.clone(), temperature=0.05) < 0.1  # near-perfect retrieval at a sharp temperature
    frames = th.randint(0, 256, (4, 3, 32, 32), dtype=th.uint8)
    view = augment(frames)
    assert view.shape == frames.shape and float(view.min()) >= 0 and float(view.max()) <= 255
    assert not th.equal(view, frames.float())


def test_encoding_in_chunks_draws_the_same_shifts_and_maps() -> None:
    from share_rl_algos.vision.features import encode_observations

    rng = np.random.default_rng(0)
    frames = {"image": rng.integers(0, 256, (5, 128, 128, 3), dtype=np.uint8), "state": np.zeros((5, 2))}
    encoder = load_encoder()
    whole = encode_observations(frames, encoder, image_shifts=2, rng=np.random.default_rng(3))
    chunked = encode_observations(frames, encoder, image_shifts=2, rng=np.random.default_rng(3), chunk=4)  # 1 frame
    assert whole[SHIFTED_KEY].shape == chunked[SHIFTED_KEY].shape == (5, 2, 128, 4, 4)
    for key in (FEATURE_KEY, SHIFTED_KEY):
        np.testing.assert_allclose(chunked[key], whole[key], atol=1e-4)
    empty = encode_observations({k: v[:0] for k, v in frames.items()}, encoder, image_shifts=2)
    assert empty[FEATURE_KEY].shape == (0, 128, 4, 4) and empty[SHIFTED_KEY].shape == (0, 2, 128, 4, 4)
