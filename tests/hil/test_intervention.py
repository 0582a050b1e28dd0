"""The intervention contract: masking, flags, per-episode statistics, eval mode, determinism, VecEnv."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

import share_rl_envs  # noqa: F401
from share_rl_envs.hil import HumanPersona, InterventionWrapper, ScriptedOperator
from share_rl_envs.registration import env_id


class FixedOperator:
    """Overrides on the given steps with a fixed 6-D command."""

    def __init__(self, steps, command):
        self.steps, self.command, self.t = set(steps), np.asarray(command, float), 0

    def reset(self, env, seed=None):
        self.t = 0

    def act(self, env, obs, policy_action):
        self.t += 1
        return self.command if self.t in self.steps else None


def test_override_replaces_only_the_learned_axes() -> None:
    # command: vx = 10 mm/s, vz = -20 mm/s (not learned in AMP: masked), wc = 0.375 rad/s
    op = FixedOperator({2}, [0.01, 0.0, -0.02, 0.3, 0.0, 0.375])
    env = InterventionWrapper(gym.make(env_id("handd", "AMP"), vision=False), op)
    env.reset(seed=0)
    policy = np.array([0.2, -0.4, 0.9], dtype=np.float32)
    _, _, _, _, info1 = env.step(policy)
    assert info1["intervention"] is False
    np.testing.assert_allclose(info1["executed_action"], policy)
    _, _, _, _, info2 = env.step(policy)
    assert info2["intervention"] is True
    np.testing.assert_allclose(info2["executed_action"], [0.5, 0.0, 0.5], atol=1e-6)  # env action units
    np.testing.assert_allclose(info2["policy_action"], policy)


def test_six_dof_env_takes_all_six_axes() -> None:
    op = FixedOperator({1}, [0.01, 0.0, -0.02, 0.0, 0.0, 0.375])
    env = InterventionWrapper(gym.make("ShareRL/HanDD-6DoF-v1", vision=False), op)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(6))
    np.testing.assert_allclose(info["executed_action"], [0.5, 0, -1.0, 0, 0, 0.5], atol=1e-6)


def test_episode_statistics_and_eval_mode() -> None:
    op = FixedOperator({1, 2, 3}, [0.0] * 6)
    env = InterventionWrapper(gym.make("ShareRL/HanDD-AMP-v1", vision=False, max_episode_steps=10), op)
    env.reset(seed=0)
    done = False
    n = 0
    while not done:
        _, _, terminated, truncated, info = env.step(np.zeros(3))
        n += 1
        done = terminated or truncated
    stats = info["episode_interventions"]
    assert stats["steps"] == 3 and stats["intervened"] and stats["rate"] == pytest.approx(3 / n)
    env.eval_mode = True
    env.reset(seed=0)
    for _ in range(3):
        _, _, _, _, info = env.step(np.zeros(3))
        assert info["intervention"] is False


def test_scripted_operator_is_deterministic_given_the_seed() -> None:
    def run():
        env = InterventionWrapper(gym.make("ShareRL/HanDD-AMP-v1", vision=False), ScriptedOperator("expert"))
        env.reset(seed=4)
        return [env.step(np.zeros(3))[4]["executed_action"] for _ in range(15)]

    np.testing.assert_array_equal(np.array(run()), np.array(run()))


def test_human_persona_moves_one_axis_at_a_time() -> None:
    persona = HumanPersona(one_axis_at_a_time=True, reaction_delay_steps=0, noise=0.0, pause_prob=0.0,
                           mistake_prob=0.0)
    env = InterventionWrapper(gym.make("ShareRL/HanDD-AMP-v1", vision=False), ScriptedOperator("expert", persona))
    env.reset(seed=1)
    moving = [np.count_nonzero(np.abs(env.step(np.zeros(3))[4]["executed_action"]) > 1e-6) for _ in range(10)]
    assert max(moving) == 1


def test_expert_operator_solves_the_amp_task() -> None:
    env = InterventionWrapper(gym.make("ShareRL/HanDD-AMP-v1", vision=False), ScriptedOperator("expert"))
    successes = []
    for seed in range(10):
        env.reset(seed=seed)
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(np.zeros(3))
            done = terminated or truncated
        successes.append(info["is_success"])
    assert np.mean(successes) >= 0.8


def test_corrective_operator_steps_in_when_the_policy_drifts_away() -> None:
    env = InterventionWrapper(gym.make(env_id("handd", "AMP"), vision=False), ScriptedOperator("corrective"))
    env.reset(seed=0)
    away = np.array([1.0, 0.0, 0.0], dtype=np.float32)  # +x: further from the slot (reset is at x ~ +20 mm)
    flags = [env.step(away)[4]["intervention"] for _ in range(30)]
    assert any(flags)
    assert not all(flags), "corrections are short: control goes back to the policy"
    # a policy that does the right thing is left alone
    env.reset(seed=0)
    from share_rl_envs.tasks.oracles import AMPOracle

    good = AMPOracle(env)
    obs = None
    quiet = []
    for _ in range(20):
        obs, _, terminated, truncated, info = env.step(good(obs))
        quiet.append(info["intervention"])
        if terminated or truncated:
            break
    assert not any(quiet)


def test_corrective_operator_corrects_a_centred_but_turned_plug_resting_on_the_housing() -> None:
    """A human sees a plug that sits centred but turned on the housing and rotates it; so must the persona."""
    env = InterventionWrapper(gym.make(env_id("handd", "AMP"), vision=False), ScriptedOperator("corrective", seed=0))
    env.reset(seed=0, options={"tcp_position": [0.0, 0.0, 0.01], "tcp_rotvec": [0.0, 0.0, np.radians(3.0)]})
    still = np.zeros(3, dtype=np.float32)  # the policy does nothing: centred, 3 deg off in c
    flags = [env.step(still)[4]["intervention"] for _ in range(30)]
    assert not flags[0], "no instant takeover: the operator waits to see the plug jammed"
    assert any(flags), "a jam with the yaw off must be corrected"
    c = env.unwrapped.sim.tcp_pose6()[5]
    assert abs(c) < np.radians(3.0), "the correction turns the plug towards the slot"


def test_corrective_operator_finishes_a_6dof_insertion_for_a_policy_that_does_nothing() -> None:
    """In 6-DoF envs only the policy pushes z: an operator that hands back once aligned (as in AMP
    envs) left every corrected episode hovering, and HIL-SERL's online data held no success. It waits
    1.5 s to see the plug stay up (``hover``), then finishes within the registered 90-step horizon
    (it keeps z at the hover height, down once aligned, while aligning one axis at a time; waiting the
    3 s of ``no_progress`` left too little time: 0 of 6)."""
    operator = ScriptedOperator("corrective", seed=0)
    env = InterventionWrapper(gym.make(env_id("handd", "6DoF"), vision=False), operator)
    still = np.zeros(6, dtype=np.float32)
    outcomes = []
    for k in range(6):
        env.reset(seed=k)
        flags, done = [], False
        while not done:
            _, _, terminated, truncated, info = env.step(still)
            flags.append(info["intervention"])
            done = terminated or truncated
        assert not any(flags[:operator.hover_steps]), "the operator first waits to see the plug stay up"
        i = flags.index(True)
        assert all(flags[i:]), "once it took over, it finishes: no hand-back in 6-DoF"
        assert [c["trigger"] for c in operator.corrections] == ["hover"]
        outcomes.append(info["is_success"])
    assert sum(outcomes) >= 2, f"{sum(outcomes)} of 6 corrected do-nothing episodes inserted within 90 steps"

def test_works_under_an_sb3_vec_env() -> None:
    op = FixedOperator({1}, [0.01, 0, 0, 0, 0, 0])
    venv = DummyVecEnv([lambda: InterventionWrapper(gym.make(env_id("handd", "AMP"), vision=False), op)])
    venv.reset()
    _, _, _, infos = venv.step(np.zeros((1, 3)))
    assert infos[0]["intervention"] is True


def test_bad_operator_mode_and_foreign_env() -> None:
    with pytest.raises(ValueError, match="unknown operator mode"):
        ScriptedOperator("lazy")
    with pytest.raises(TypeError, match="action_spec"):
        InterventionWrapper(gym.make("CartPole-v1"), ScriptedOperator())
