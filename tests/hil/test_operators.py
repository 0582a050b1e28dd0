"""The corrective scripted operator behaves like a person watching the robot: it takes over when the
policy fails, not when it is slow, and its corrections are short. Run with ``-s`` to see the rates."""

from __future__ import annotations

import inspect
from dataclasses import replace
from typing import Callable

import gymnasium as gym
import numpy as np
import pytest

import share_rl_envs  # noqa: F401
from share_rl_envs.hil import InterventionWrapper, ScriptedOperator
from share_rl_envs.hil.operators import (CORRECTIVE_OPERATOR_KWARGS, CORRECTIVE_OPERATOR_VERSION,
                                         CORRECTIVE_OPERATOR_VERSIONS, TRIGGERS, HumanPersona, HumanTraits)
from share_rl_envs.registration import env_id
from share_rl_envs.tasks.oracles import AMPOracle

SEEDS = range(10)
#: A policy: (env, observation, rng, step) -> action.
Policy = Callable[[gym.Env, dict, np.random.Generator, int], np.ndarray]


def _env(**operator_kwargs) -> InterventionWrapper:
    return InterventionWrapper(gym.make(env_id("handd", "AMP"), vision=False),
                               ScriptedOperator("corrective", seed=0, **operator_kwargs))


def _rollouts(env: InterventionWrapper, policy: Policy, seeds=SEEDS) -> list[dict]:
    """One episode per seed: the intervention flags, the success and the operator's corrections."""
    episodes = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(1000 + seed)
        flags, done = [], False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(env, obs, rng, len(flags)))
            flags.append(info["intervention"])
            done = terminated or truncated
        episodes.append({"flags": flags, "success": info["is_success"], "corrections": list(env.operator.corrections)})
    return episodes


def _rate(episodes: list[dict]) -> float:
    return sum(sum(e["flags"]) for e in episodes) / sum(len(e["flags"]) for e in episodes)


def _triggers(episodes: list[dict]) -> dict[str, int]:
    counts = dict.fromkeys(TRIGGERS, 0)
    for e in episodes:
        for c in e["corrections"]:
            counts[c["trigger"]] += 1
    return counts


def _report(name: str, episodes: list[dict]) -> None:
    print(f"\n{name}: corrected on {_rate(episodes):.3f} of {sum(len(e['flags']) for e in episodes)} steps, "
          f"{sum(e['success'] for e in episodes)}/{len(episodes)} successes, triggers {_triggers(episodes)}")


def _oracle(env, obs, rng, t) -> np.ndarray:
    return AMPOracle(env)(obs)


def _noisy_oracle(env, obs, rng, t) -> np.ndarray:
    return np.clip(_oracle(env, obs, rng, t) + rng.normal(0.0, 0.3, 3), -1.0, 1.0).astype(np.float32)


def _do_nothing(env, obs, rng, t) -> np.ndarray:
    return np.zeros(3, dtype=np.float32)


def _slow_oracle(env, obs, rng, t) -> np.ndarray:
    return 0.3 * _oracle(env, obs, rng, t)


def test_a_noisy_near_oracle_policy_is_rarely_corrected() -> None:
    episodes = _rollouts(_env(), _noisy_oracle)
    _report("noisy oracle (std 0.3)", episodes)
    assert _rate(episodes) <= 0.10


def test_a_do_nothing_policy_is_corrected_on_a_large_share_of_its_steps() -> None:
    """Taken over in every episode, once the plug has sat still on the housing for 2 s. The share stays
    below one half: in AMP envs the operator hands back once the plug has dropped into the slot mouth,
    and MP-Net's push then slides it down (~1.5 s) with the policy in control."""
    episodes = _rollouts(_env(), _do_nothing)
    _report("do-nothing", episodes)
    assert all(any(e["flags"]) for e in episodes)
    assert _triggers(episodes)["jam"] >= len(episodes)
    assert all(not any(e["flags"][:20]) for e in episodes), "2 s of patience first"
    assert _rate(episodes) > 0.35


@pytest.mark.parametrize("axis, speed", [(0, 1.0), (0, 0.3), (1, 1.0), (2, 1.0)], ids=["x", "x-slow", "y", "c"])
def test_a_policy_that_drifts_away_is_taken_over_within_a_second(axis: int, speed: float) -> None:
    """Five good steps, then away from the slot along one axis."""
    switch = 5

    def drifting(env, obs, rng, t):
        if t < switch:
            return _oracle(env, obs, rng, t)
        action = np.zeros(3, dtype=np.float32)
        pose = env.unwrapped.sim.tcp_pose6()
        action[axis] = speed * np.sign(pose[(0, 1, 5)[axis]] or 1.0)  # the sign of the offset: away
        return action

    episodes = _rollouts(_env(), drifting, seeds=range(5))
    delays = [e["flags"].index(True) - switch for e in episodes]
    print(f"\ndrift along {'xyc'[axis]} at {speed:.0%} of top speed: taken over {delays} steps after it began")
    assert all(0 <= d <= 10 for d in delays)
    assert all(e["corrections"][0]["trigger"] == "drift" for e in episodes)


def test_a_slow_but_steadily_converging_policy_is_not_taken_over() -> None:
    episodes = _rollouts(_env(), _slow_oracle)
    _report("oracle at 0.3x", episodes)
    counts = _triggers(episodes)
    assert counts["no_progress"] == 0 and counts["jam"] == 0
    assert _rate(episodes) <= 0.02
    assert sum(e["success"] for e in episodes) >= 8, "left alone, the slow policy gets there"
    assert _rate(_rollouts(_env(), _oracle, seeds=range(5))) == 0.0


def _runs(flags: list[bool]) -> list[tuple[int, int]]:
    """(start, length) of each stretch of intervened steps."""
    runs, start = [], None
    for i, flag in enumerate(flags + [False]):
        if flag and start is None:
            start = i
        elif not flag and start is not None:
            runs.append((start, i - start))
            start = None
    return runs


def _away(env, obs, rng, t) -> np.ndarray:
    x = env.unwrapped.sim.tcp_pose6()[0]
    return np.array([np.sign(x) or 1.0, 0.0, 0.0], dtype=np.float32)


def _random(env, obs, rng, t) -> np.ndarray:
    return rng.uniform(-1.0, 1.0, 3).astype(np.float32)


@pytest.mark.parametrize("max_steps", [20, 6])
def test_corrections_hand_back_within_the_maximum_duration(max_steps: int) -> None:
    env = _env(max_correction_steps=max_steps)
    cooldown = env.operator.cooldown_steps
    lengths, ends = [], []
    for policy in (_do_nothing, _away, _random):
        for e in _rollouts(env, policy, seeds=range(4)):
            runs = _runs(e["flags"])
            assert len(runs) == len(e["corrections"])
            for (start, length), c in zip(runs, e["corrections"]):
                assert length <= max_steps and (c["start"], c["steps"]) == (start, length)
                ends.append(c["ended"])
            for (start, length), (next_start, _), c in zip(runs, runs[1:], e["corrections"][1:]):
                gap = next_start - (start + length)
                assert gap >= 1 and (gap >= cooldown or c["trigger"] == "workspace")
            lengths += [length for _, length in runs]
    print(f"\nmax_correction_steps={max_steps}: {len(lengths)} corrections, mean {np.mean(lengths):.1f} steps, "
          f"longest {max(lengths)}; ended: {ends.count('aligned')} aligned, {ends.count('max_steps')} at the limit")
    assert max(lengths) <= max_steps
    if max_steps >= 10:
        assert "aligned" in ends, "a correction ends early once the plug is back in the slot mouth"


def test_every_threshold_is_a_documented_keyword() -> None:
    doc = ScriptedOperator.__doc__
    names = list(inspect.signature(ScriptedOperator.__init__).parameters)[1:]
    assert len(names) > 10
    for name in names:
        assert f":param {name}:" in doc, name


def _traits_out(persona: HumanPersona, steps: int, seed: int = 0) -> list[np.ndarray]:
    human = HumanTraits(persona, seed)
    return [human(np.arange(1.0, 7.0) * (k + 1)) for k in range(steps)]


def test_human_traits_apply_each_trait_as_documented() -> None:
    """The one helper every scripted human (ScriptedOperator, SpaceMousePerson) passes its commands through."""
    target = np.arange(1.0, 7.0)
    ideal = HumanPersona.ideal()
    assert all(np.array_equal(out, target * (k + 1)) for k, out in enumerate(_traits_out(ideal, 5)))
    late = _traits_out(replace(ideal, reaction_delay_steps=2), 4)
    assert not late[0].any() and not late[1].any()
    assert np.array_equal(late[2], target) and np.array_equal(late[3], 2 * target)
    paused = _traits_out(replace(ideal, pause_prob=1.0, pause_steps=2), 6)  # a pause starts after the step
    assert [bool(out.any()) for out in paused] == [True, False, False, True, False, False]
    wrong = _traits_out(replace(ideal, mistake_prob=1.0, mistake_steps=1), 4)
    assert [float(np.sign(out[0])) for out in wrong] == [1.0, -1.0, 1.0, -1.0]
    noisy = np.array(_traits_out(replace(ideal, noise=0.1), 400)) / (np.arange(1.0, 7.0) * np.arange(1, 401)[:, None])
    assert abs(noisy.mean() - 1.0) < 0.01 and 0.09 < noisy.std() < 0.11


def test_human_traits_reseed_and_drop_pending() -> None:
    persona = HumanPersona(pause_prob=0.2, mistake_prob=0.2, noise=0.3, reaction_delay_steps=1)
    human = HumanTraits(persona, seed=3)
    first = [human(np.arange(1.0, 7.0) * (k + 1)) for k in range(30)]
    human.reset(3)
    again = [human(np.arange(1.0, 7.0) * (k + 1)) for k in range(30)]
    assert all(np.array_equal(a, b) for a, b in zip(first, again))
    assert all(np.array_equal(a, b) for a, b in zip(first, _traits_out(persona, 30, seed=3)))
    human.drop_pending()
    assert not human(np.ones(6)).any(), "a command still on its way is dropped when someone takes over"


def test_every_operator_version_has_its_description_and_keywords() -> None:
    assert set(CORRECTIVE_OPERATOR_KWARGS) == set(CORRECTIVE_OPERATOR_VERSIONS)
    assert CORRECTIVE_OPERATOR_VERSION == max(CORRECTIVE_OPERATOR_VERSIONS)
    assert CORRECTIVE_OPERATOR_KWARGS[CORRECTIVE_OPERATOR_VERSION] == {}  # the defaults are the newest
    names = set(inspect.signature(ScriptedOperator.__init__).parameters)
    assert all(set(kwargs) <= names for kwargs in CORRECTIVE_OPERATOR_KWARGS.values())


def test_a_drift_that_was_corrected_is_not_held_against_the_policy_again() -> None:
    """Drift away along x until taken over, then drive like the oracle: one correction per episode. The
    drift before the takeover was acted on; after the hand-back only new drift counts."""

    def drifts_once(env, obs, rng, t):
        if env.operator.corrections:  # taken over (or handed back): behave from now on
            return _oracle(env, obs, rng, t)
        if t < 5:
            return _oracle(env, obs, rng, t)
        action = np.zeros(3, dtype=np.float32)
        action[0] = np.sign(env.unwrapped.sim.tcp_pose6()[0] or 1.0)
        return action

    episodes = _rollouts(_env(), drifts_once, seeds=range(5))
    _report("drift once, then oracle", episodes)
    assert all(e["corrections"][0]["trigger"] == "drift" for e in episodes)
    assert [len(e["corrections"]) for e in episodes] == [1] * len(episodes)
    # version 1 held the corrected drift against the policy again after the hand-back
    old = _rollouts(_env(**CORRECTIVE_OPERATOR_KWARGS[1]), drifts_once, seeds=range(5))
    _report("the same under operator version 1", old)
    assert sum(len(e["corrections"]) > 1 for e in old) >= 3
