"""Rendering across os.fork(): forked vector-env workers render after the parent has rendered,
or refuse within seconds naming ``context="spawn"``; they never hang.

Each case runs in a fresh interpreter under a hard timeout, so a hang fails the test instead of CI.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

TIMEOUT_S = 120

PRELUDE = """
import faulthandler, os, sys, time
faulthandler.dump_traceback_later(100, exit=True)  # a hang prints where it hangs
import numpy as np
import gymnasium as gym
import share_rl_envs  # noqa: F401

ENV_ID = "ShareRL/HanDD-AMP-v3"

def render_in_parent():
    env = gym.make(ENV_ID)
    obs, _ = env.reset(seed=0)  # the wrist image: the parent now holds an EGL context
    assert obs["image"].std() > 5
    return env, obs["image"]
"""

CASES = {
    "async_fork": """
        env, parent_image = render_in_parent()
        envs = gym.vector.AsyncVectorEnv([lambda: gym.make(ENV_ID) for _ in range(2)], context="fork")
        obs, _ = envs.reset(seed=[0, 1])
        np.testing.assert_array_equal(obs["image"][0], parent_image)  # same seed: the same picture
        assert obs["image"][1].std() > 5 and not np.array_equal(obs["image"][0], obs["image"][1])
        obs, *_ = envs.step(envs.action_space.sample())
        envs.close()
        obs, _ = env.reset(seed=0)  # the parent renders again (a fresh context), unchanged
        np.testing.assert_array_equal(obs["image"], parent_image)
        print("OK")
    """,
    "make_vec_async": """
        env, parent_image = render_in_parent()
        envs = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="async")
        obs, _ = envs.reset(seed=[0, 1])
        np.testing.assert_array_equal(obs["image"][0], parent_image)
        envs.step(envs.action_space.sample())
        envs.close()
        print("OK")
    """,
    "sb3_subproc_fork": """
        from stable_baselines3.common.vec_env import SubprocVecEnv
        env, parent_image = render_in_parent()
        envs = SubprocVecEnv([lambda: gym.make(ENV_ID) for _ in range(2)], start_method="fork")
        envs.seed(0)
        obs = envs.reset()
        assert obs["image"].shape == (2, 128, 128, 3) and obs["image"].std() > 5
        envs.step(np.zeros((2, 3), np.float32))
        envs.close()
        print("OK")
    """,
    "foreign_context_refused": """
        import mujoco
        env, parent_image = render_in_parent()
        # A context the package does not own (the user's own renderer) stays open across the fork:
        # the display cannot be released, so forked workers must refuse to render, quickly.
        model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
        own = mujoco.Renderer(model, 32, 32)
        own.update_scene(mujoco.MjData(model))
        own.render()
        envs = gym.vector.AsyncVectorEnv([lambda: gym.make(ENV_ID) for _ in range(2)], context="fork")
        start = time.monotonic()
        try:
            envs.reset(seed=[0, 1])
        except RuntimeError as error:
            assert 'context="spawn"' in str(error), error
            assert time.monotonic() - start < 30
            print("REFUSED")
        else:
            raise AssertionError("a forked worker rendered with an inherited EGL display")
        finally:
            envs.close(terminate=True)
        # Without vision nothing renders: forked workers work here too.
        envs = gym.vector.AsyncVectorEnv([lambda: gym.make(ENV_ID, vision=False) for _ in range(2)], context="fork")
        envs.reset(seed=[0, 1])
        envs.close()
        assert own.render().shape == (32, 32, 3)  # the user's renderer is untouched
        assert env.reset(seed=0)[0]["image"].std() > 5
        print("OK")
    """,
}


def run_case(name: str) -> subprocess.CompletedProcess:
    script = PRELUDE + textwrap.dedent(CASES[name])
    try:
        return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired as error:
        pytest.fail(f"{name} hung for {TIMEOUT_S} s:\n{error.stdout}\n{error.stderr}")


@pytest.mark.parametrize("name", ["async_fork", "make_vec_async", "sb3_subproc_fork"])
def test_forked_workers_render_after_the_parent_rendered(name) -> None:
    result = run_case(name)
    assert result.returncode == 0 and result.stdout.strip().endswith("OK"), result.stdout + result.stderr


def test_forked_workers_refuse_quickly_when_the_parent_keeps_a_foreign_context() -> None:
    result = run_case("foreign_context_refused")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "REFUSED" in result.stdout and result.stdout.strip().endswith("OK"), result.stdout + result.stderr
