"""Regression test from the review of the v2 change: in the 6-DoF envs the corrective operator "finishes the
insertion" (docs/human_in_the_loop.md, ScriptedOperator's docstring) - but only with a raised horizon.

With the envs' own 90-step horizon it waits 3 s (``no_progress_steps``) and then cannot insert in the 6 s
left (the persona needs 7-10 s): 0 of 6 do-nothing episodes succeed on HanDD-6DoF-v2, so HIL-SERL's
corrected online episodes hold no success again (the operator before 9f42448 finished >= 2 of 6).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import share_rl_envs  # noqa: F401
from share_rl_envs.hil import InterventionWrapper, ScriptedOperator
from share_rl_envs.registration import env_id


def test_corrective_operator_finishes_6dof_insertions_within_the_registered_horizon() -> None:
    env = InterventionWrapper(gym.make(env_id("handd", "6DoF"), vision=False), ScriptedOperator("corrective", seed=0))
    still = np.zeros(6, dtype=np.float32)
    successes = 0
    for k in range(6):
        env.reset(seed=k)
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(still)
            done = terminated or truncated
        successes += int(info["is_success"])
    assert successes >= 2, f"{successes} of 6 corrected do-nothing episodes inserted within the 90-step horizon"
