"""benchmarks/force_safety.py: what the soak counts (only the learned primitive's own F/T samples) and its window maths."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import share_rl_envs  # noqa: F401
from benchmarks import force_safety
from share_rl_envs.core.controller import AxisMode
from share_rl_envs.sim.insertion_sim import InsertionSim
from share_rl_envs.tasks.oracles import OraclePolicy

#: A reading no AMP2 sample reaches; written into the traces of every control step that is not AMP2's.
POISON = 1e6


def test_force_safety_counts_only_amp2_samples(monkeypatch) -> None:
    """On the env step that ends AMP2 the scripted snap-in and hold run too (one ``sim.step`` each),
    so ``sim.last_ft_trace`` after ``env.step`` is the last MP4/MP5 control step, not AMP2's.

    Every trace of a command without a FORCE axis (MP1, MP3, MP4, MP5: AMP2 is the only primitive
    with one) is poisoned; the soak must never see the poison.
    """
    made: dict = {}
    real_make = gym.make

    def make(*args, **kwargs):
        made["env"] = real_make(*args, **kwargs)
        return made["env"]

    class OracleAdversary:  # reaches AMP2's exit every episode, so the scripted snap-in runs
        def __init__(self, name, dim, rng) -> None:
            self.policy = None

        def __call__(self) -> np.ndarray:
            self.policy = self.policy or OraclePolicy(made["env"])
            return self.policy()

    real_step = InsertionSim.step

    def step(self, command):
        stats = real_step(self, command)
        if AxisMode.FORCE not in command.modes and self.last_ft_trace is not None:
            self.last_ft_trace.reading[:] = POISON
        return stats

    monkeypatch.setattr(force_safety.gym, "make", make)
    monkeypatch.setattr(force_safety, "Adversary", OracleAdversary)
    monkeypatch.setattr(InsertionSim, "step", step)
    record = force_safety.soak("ShareRL/HanDD-AMP-v3", "random", steps=40)
    assert record["outcomes"].get("latched", 0) >= 1  # the exit step (AMP2 + snap-in + hold) was soaked
    assert max(record["peak_N"].values()) < POISON, "samples of the snap-in/hold were counted as AMP2's"


def test_sustained_excess_is_the_largest_window_mean() -> None:
    excess = np.zeros((10, 6))
    excess[3:6, 2] = 3.0  # 3 samples at 3 N over the limit
    got = force_safety.sustained_excess(excess, window=5)
    assert got[2] == 9.0 / 5 and got[0] == 0.0
    assert np.all(force_safety.sustained_excess(excess[:4], window=5) == -np.inf)


def test_a_soak_runs_with_the_grasp_it_names() -> None:
    from benchmarks.force_safety import soak

    record = soak("ShareRL/HanDD-AMP-v3", "random", steps=15, grasp="compliant")
    assert record["grasp"] == "compliant" and record["amp_samples"] > 0 and record["sim_unstable"] == 0
