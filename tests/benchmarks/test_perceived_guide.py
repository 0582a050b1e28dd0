"""The perceived-pose guide: its training frames come from AMP2's states; a blind read-out's error is the offset."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from benchmarks.perceived_guide import PerceivedPose, amp2_poses, evaluate, render_poses, rollout
from share_rl_algos.vision import load_encoder
from share_rl_envs.registration import env_id
from share_rl_envs.sim.connectors import CONNECTORS
from share_rl_envs.tasks.oracles import AMPGuide


class _Blind(th.nn.Module):
    """A read-out that reads (0 mm, 0 mm, 0 deg) from every frame: the plug looks aligned."""

    def forward(self, observations):
        return th.zeros(len(next(iter(observations.values()))), 3)


def test_the_privileged_guide_inserts():
    r = evaluate("handd", "privileged", None, episodes=1, seed=0)
    assert r["success_rate"] == 1.0 and r["privileged"] and r["near_slot_steps"] > 0


def test_a_blind_read_outs_error_is_minus_the_true_pose_at_every_step():
    env = gym.make(env_id("handd", "AMP"))
    info, _, errors, true = rollout(env, AMPGuide(), PerceivedPose(load_encoder(), _Blind()), seed=0)
    assert not info["is_success"]  # nothing steers the plug to the slot
    assert np.allclose(np.array(errors), -true * [1e3, 1e3, np.degrees(1.0)])
    assert np.allclose(true, true[0], atol=2e-3)  # a 2 N push on the housing's top, no lateral command


def test_amp2_poses_span_the_start_to_the_slot_and_label_their_frames():
    poses = amp2_poses(120, seed=5)
    offsets = np.hypot(poses[:, 0], poses[:, 1]) * 1e3
    assert len(poses) == 120 and offsets.max() > 10.0 and offsets.min() < 2.0  # from AMP2's start to the slot
    images, labels = render_poses(poses[:4], iter(lambda: CONNECTORS["wide"], None), 2, seed=0, looks=True)
    assert images.shape == (4, 128, 128, 3) and images.std() > 1.0
    assert labels[:, 0] == pytest.approx(poses[:4, 0] * 1e3) and labels[:, 2] == pytest.approx(np.degrees(poses[:4, 5]))
