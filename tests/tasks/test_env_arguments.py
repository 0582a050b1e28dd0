"""Every env keyword argument is checked for type and range; actions must be real numbers."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import share_rl_envs  # noqa: F401
from share_rl_envs.tasks.handd_6dof import HanDD6DoFEnv
from share_rl_envs.tasks.handd_amp import HanDDAMPEnv

BAD_KWARGS = [
    # booleans must be real booleans: bool() would turn all of these into True
    ({"vision": "no"}, TypeError, r"vision must be a bool \(True or False\), got 'no' \(str\)"),
    ({"vision": "False"}, TypeError, r"vision must be a bool \(True or False\), got 'False' \(str\)"),
    ({"vision": 1}, TypeError, r"vision must be a bool \(True or False\), got 1 \(int\)"),
    ({"vision": None}, TypeError, r"vision must be a bool"),
    ({"sensor_noise": -3}, TypeError, r"sensor_noise must be a bool \(True or False\), got -3 \(int\)"),
    ({"sensor_noise": "off"}, TypeError, r"sensor_noise must be a bool"),
    ({"require_in_slot": "yes"}, TypeError, r"require_in_slot must be a bool"),
    ({"require_in_slot": 0}, TypeError, r"require_in_slot must be a bool"),
    # numbers must be real, finite numbers in range
    ({"clearance": "0.2"}, TypeError, r"clearance must be a finite number \(radial clearance, m\), got '0.2' \(str\)"),
    ({"clearance": None}, TypeError, r"clearance must be a finite number"),
    ({"clearance": True}, TypeError, r"clearance must be a finite number"),
    ({"clearance": 5e-3}, ValueError, r"clearance=0.005 m is outside the supported range \[5e-05, 0.001\] m"),
    ({"clearance": float("nan")}, ValueError, r"clearance must be a finite number"),
    ({"chamfer": "1mm"}, TypeError, r"chamfer must be a finite number \(m\)"),
    ({"chamfer": -1e-3}, ValueError, r"chamfer=-0.001 m is outside the supported range \[0, 0.003\] m"),
    ({"reset_noise_scale": -1}, ValueError, r"reset_noise_scale must be a finite number >= 0 \(1 = the paper's"),
    ({"reset_noise_scale": float("inf")}, ValueError, r"reset_noise_scale must be a finite number >= 0"),
    ({"reset_noise_scale": "1"}, TypeError, r"reset_noise_scale must be a finite number >= 0 .*got '1' \(str\)"),
    ({"reset_noise_scale": 1j}, TypeError, r"reset_noise_scale must be a finite number"),
    ({"image_size": 8}, ValueError, r"image_size must be an integer >= 16 and <= 4096, got 8"),
    ({"image_size": 100_000}, ValueError, r"image_size must be an integer >= 16 and <= 4096"),
    ({"image_size": 64.0}, TypeError, r"image_size must be an integer >= 16 and <= 4096, got 64.0 \(float\)"),
    ({"frame_stack": 0}, ValueError, r"frame_stack must be an integer >= 1, got 0"),
    ({"frame_stack": True}, TypeError, r"frame_stack must be an integer >= 1, got True \(bool\)"),
    ({"max_episode_steps": "90"}, TypeError, r"max_episode_steps must be an integer >= 1"),
    ({"max_episode_steps": 0}, ValueError, r"max_episode_steps must be an integer >= 1"),
    ({"render_size": 4}, ValueError, r"render_size must be an integer >= 16"),
    # the local view: a (u, v, side) crop inside the full wrist view, or None for the full view
    ({"camera_crop": 0.7}, ValueError, r"camera_crop=0.7 must be \(u, v, side\) fractions of the full view, e.g. "
                                       r"\(0.5, 0.55, 0.7\), or None for the full view"),
    ({"camera_crop": (0.2, 0.55, 0.7)}, ValueError, r"reaches outside the full view: need side/2 <= u, v <= 1 - side/2"),
    ({"camera_crop": (0.5, 0.5, 0.0)}, ValueError, r"camera_crop side 0.0 must be in \[0.05, 1\]"),
    # one of a set of names
    ({"connector": "hanq"}, ValueError, r"unknown connector 'hanq'; valid choices: \['handd', 'twin_key', 'wide'\]"),
    ({"connector": None}, TypeError, r"connector must be a str, one of \['handd', 'twin_key', 'wide'\], got None"),
    ({"limiter": "soft"}, ValueError, r"unknown limiter 'soft'; valid choices: \['adaptive', 'static', 'reference_error'\]"),
    ({"limiter": 1}, TypeError, r"limiter must be a str"),
    ({"reward": "shaped"}, ValueError, r"unknown reward 'shaped'; valid choices: \['sparse', 'dense'\]"),
    ({"reward": 0}, TypeError, r"reward must be a str"),
    ({"pose_in_state": "some"}, ValueError, r"unknown pose_in_state 'some'; valid choices: \['unlearned', 'all', 'none'\]"),
    ({"render_mode": "video"}, ValueError, r"unknown render_mode 'video'; valid choices: \['rgb_array'.*\] or None"),
    ({"render_mode": 1}, TypeError, r"render_mode must be a str, one of .* or None, got 1 \(int\)"),
    # callables are checked at construction, not at the first step
    ({"success_classifier": "x"}, TypeError,
     r"success_classifier must be None or a callable \(obs -> probability of success\), got 'x' \(str\)"),
    ({"success_classifier": 0.5}, TypeError, r"success_classifier must be None or a callable"),
    # limiter_kwargs: the keys of the chosen limiter
    ({"limiter_kwargs": {"deadbnd": 1.0}}, ValueError,
     r"limiter_kwargs \(limiter='adaptive'\) has unknown key\(s\) \['deadbnd'\]; valid keys: \['specs', 'deadband', "),
    ({"limiter": "static", "limiter_kwargs": {"max_wrench": [1] * 6}}, ValueError,
     r"limiter_kwargs \(limiter='static'\) has unknown key\(s\) \['max_wrench'\]; valid keys: \['limits'\]"),
    ({"limiter": "reference_error", "limiter_kwargs": {"limits": [1] * 6}}, ValueError,
     r"valid keys: \['max_wrench', 'kp'\]"),
    ({"limiter_kwargs": [("deadband", 1.0)]}, TypeError, r"limiter_kwargs \(limiter='adaptive'\) must be None or a dict"),
    ({"limiter_kwargs": {"specs": [{"f_max": 30.0, "fstar": 5.0, "alpha_min": 0.12}] * 6}}, ValueError,
     r"limiter_kwargs\['specs'\]\[0\] has unknown key\(s\) \['fstar'\]; valid keys: \['f_max', 'f_star', 'alpha_min'\]"),
    ({"limiter_kwargs": {"release_fraction": 2.0}}, ValueError, r"release_fraction"),  # values: the limiter's checks
    # unknown keyword arguments name the valid ones
    ({"visoin": False}, TypeError, r"got unknown keyword argument\(s\) \['visoin'\]; valid: \['connector', .*'vision'"),
]


@pytest.mark.parametrize("env_cls", [HanDDAMPEnv, HanDD6DoFEnv])
@pytest.mark.parametrize(("kwargs", "error", "match"), BAD_KWARGS, ids=[repr(k) for k, _, _ in BAD_KWARGS])
def test_bad_keyword_arguments_name_the_valid_values(env_cls, kwargs, error, match) -> None:
    with pytest.raises(error, match=match):
        env_cls(**kwargs)


def test_bad_keyword_arguments_through_gym_make() -> None:
    with pytest.raises(TypeError, match=r"vision must be a bool"):
        gym.make("ShareRL/HanDD-AMP-v3", vision="no")
    with pytest.raises(TypeError, match=r"success_classifier must be None or a callable"):
        gym.make("ShareRL/HanDD-6DoF-v3", success_classifier="x")


def test_good_values_of_numpy_types_work_and_match_python_types() -> None:
    numpy_kwargs = dict(vision=np.bool_(False), sensor_noise=np.bool_(True), require_in_slot=np.bool_(True),
                        image_size=np.int64(64), frame_stack=np.int32(2), max_episode_steps=np.int64(90),
                        clearance=np.float64(0.2e-3), chamfer=np.float64(1e-3), reset_noise_scale=np.float32(1.0),
                        limiter_kwargs={"deadband": (1.0, 1.0, 1.0, 0.05, 0.05, 0.05)},
                        success_classifier=None, render_mode=None, render_size=np.int64(480))
    python_kwargs = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in numpy_kwargs.items()}
    observations = []
    for kwargs in (numpy_kwargs, python_kwargs, {"vision": False}):
        env = HanDDAMPEnv(**kwargs)
        obs, _ = env.reset(seed=4)
        for action in ([0.3, -0.2, 0.1], np.array([1, 0, -1], np.int8), np.zeros(3, np.float32)):
            obs, *_ = env.step(action)
        observations.append(obs)
        env.close()
    for obs in observations[1:]:  # defaults, python and numpy spellings: the same rollout, bit for bit
        for key in obs:
            np.testing.assert_array_equal(obs[key], observations[0][key])


def test_a_classifier_is_called_and_only_checked_for_callability() -> None:
    calls = []
    env = HanDDAMPEnv(vision=False, success_classifier=lambda obs: calls.append(obs) or 0.0)
    env.reset(seed=0)
    env.step(np.zeros(3))
    assert calls
    env.close()


BAD_ACTIONS = [
    np.array([0.1j, 0, 0]), np.array([0.1 + 0j, 0, 0]), [1j, 0, 0], np.zeros(3, np.complex64),  # complex
    [True, False, True], np.ones(3, bool),  # booleans
    ["0.1", "0", "0"], "abc", np.array([b"1", b"0", b"0"]),  # text
    [None, 0, 0], None, {"x": 1},  # objects
    [[0.0, 0.0], [0.0]],  # ragged
]


@pytest.mark.parametrize("action", BAD_ACTIONS, ids=[repr(a)[:40] for a in BAD_ACTIONS])
def test_actions_must_be_real_numbers(action) -> None:
    env = HanDDAMPEnv(vision=False)
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning, a clear error instead
        with pytest.raises(ValueError, match=r"action must be an array of real numbers.*expected shape \(3,\) \(x, y, c\)"):
            env.step(action)
    env.step(np.zeros(3))  # the env is still usable after a refused action
    env.close()
