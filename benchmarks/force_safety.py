"""Force safety soak: adversarial actions on every newest env id, the F/T reading against the active limits.

Policies (``POLICIES``), each for ``--steps`` env steps per id, episodes reset as they end:
``random`` (uniform in [-1, 1]), ``saturating`` (every axis at +-1, the signs redrawn every 1-2 s),
``sign_flip`` (every axis at +-1, all signs flipped every step). Wrist images are not rendered
(``vision=False``; images do not change the physics), so the NoVision id is covered by HanDD-AMP.

Per (id, policy, grasp) record: ``steps``, ``amp_samples`` (500 Hz F/T samples inside the learned part:
AMP2 in AMP envs, every step in 6-DoF envs), ``peak_N`` (per axis, max |reading| there, N and Nm),
``peak_contact_N`` (the same for the sensor's unfiltered samples: the contact wrench with the rigid grasp, the
springs' force with the compliant one, whose sensor sits behind them), ``sustained_excess_N`` (per axis,
the largest 100 ms mean of ``|reading| - active limit``; <= 0 means the limit held on average),
``f_max`` (30 N, 10 Nm), ``sim_unstable`` (episodes that blew up), the outcomes and ``grasp`` (``--grasp``:
every env's rigid grasp, or the opt-in compliant one, ``share_rl_envs.sim.scene.GraspCompliance``). Target under
the adaptive limiter, during AMP2 (``target_applies``: the AMP envs): no sustained excess above 1 N
(0.1 Nm) and no peak above f_max. The 6-DoF envs are recorded for comparison: there the policy
drives z itself at up to 20 mm/s, and nothing structures the contact.

    python -m benchmarks.force_safety            # merges into results/force_safety.json
    python -m benchmarks.force_safety --grasp compliant --ids ShareRL/HanDD-AMP-v3   # the compliant grasp
"""

from __future__ import annotations

import argparse
import time
import warnings

import share_rl_envs  # noqa: F401
import gymnasium as gym
import numpy as np

from share_rl.results import merge_results
from share_rl_envs.core.limiters import FREE_SPACE_WRENCH
from share_rl_envs.registration import ENV_IDS, TABLE
from share_rl_envs.sim.scene import GraspCompliance

POLICIES = ("random", "saturating", "sign_flip")
#: Window of the sustained excess, s (the paper's controller settles contact in ~0.3 s).
SUSTAINED_WINDOW_S = 0.1
AXES = ("x", "y", "z", "a", "b", "c")


def soak_ids() -> list[str]:
    """Every newest id whose physics differs: the NoVision variant shares HanDD-AMP's."""
    vision_variants = {row.id for row in TABLE if row.is_newest and row.variant.vision}
    return [i for i in ENV_IDS if i in vision_variants]


class Adversary:
    """``policy(step) -> action`` for one of :data:`POLICIES`.

    :param name: the policy.
    :param dim: action dimension.
    :param rng: random generator.
    """

    def __init__(self, name: str, dim: int, rng: np.random.Generator) -> None:
        if name not in POLICIES:
            raise ValueError(f"unknown policy {name!r}; valid: {POLICIES}")
        self.name, self.dim, self.rng = name, dim, rng
        self._signs = rng.choice([-1.0, 1.0], dim)
        self._hold = 0

    def __call__(self) -> np.ndarray:
        if self.name == "random":
            return self.rng.uniform(-1.0, 1.0, self.dim)
        if self.name == "sign_flip":
            self._signs = -self._signs
            return self._signs.copy()
        if self._hold <= 0:
            self._signs = self.rng.choice([-1.0, 1.0], self.dim)
            self._hold = int(self.rng.integers(10, 21))
        self._hold -= 1
        return self._signs.copy()


def sustained_excess(excess: np.ndarray, window: int) -> np.ndarray:
    """Largest ``window``-sample mean of each column of ``excess`` (shape (n, 6)); -inf when n < window."""
    if len(excess) < window:
        return np.full(excess.shape[1], -np.inf)
    csum = np.cumsum(np.vstack([np.zeros((1, excess.shape[1])), excess]), axis=0)
    return ((csum[window:] - csum[:-window]) / window).max(axis=0)


#: grasp -> the env's ``grasp`` argument: every env's rigid grasp, or the opt-in compliant one (docs/physics.md)
GRASPS = {"rigid": None, "compliant": GraspCompliance()}


def soak(env_id: str, policy: str, steps: int, seed: int = 0, grasp: str = "rigid") -> dict:
    """Run ``policy`` for ``steps`` env steps on ``env_id`` with ``grasp`` (a :data:`GRASPS` name); return the
    record (see the module docstring)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make(env_id, vision=False, grasp=GRASPS[grasp])
    sim = env.unwrapped.sim
    if sim.config.ft_bandwidth_hz is None:
        raise ValueError(f"{env_id} has no streamed F/T reading (ft_bandwidth_hz=None); soak a v2 or newer id")
    rng = np.random.default_rng(seed)
    adversary = Adversary(policy, env.action_space.shape[0], rng)
    # The env step that ends AMP2 also runs the snap-in and hold (one sim.step each), and each overwrites
    # sim.last_ft_trace: record every control step's trace; AMP2's is the first of its env step.
    traces: list = []
    sim_step = sim.step

    def recording_step(command):
        stats = sim_step(command)
        traces.append(sim.last_ft_trace)
        return stats

    sim.step = recording_step
    structured = env.unwrapped.action_spec.dim < 6
    window = int(round(SUSTAINED_WINDOW_S / sim.config.scene.timestep))
    peak, peak_contact = np.zeros(6), np.zeros(6)
    best_excess = np.full(6, -np.inf)
    outcomes: dict[str, int] = {}
    unstable = episodes = samples = 0
    start = time.perf_counter()
    env.reset(seed=seed)
    episode_excess: list[np.ndarray] = []
    done_steps = 0
    while done_steps < steps:
        learned = not structured or env.unwrapped.runner.current == "AMP2_insert"
        traces.clear()
        _, _, terminated, truncated, info = env.step(adversary())
        done_steps += 1
        trace = traces[0] if traces else None  # the learned primitive's control step
        if learned and trace is not None:
            reading = np.abs(trace.reading)
            np.maximum(peak, reading.max(axis=0), out=peak)
            np.maximum(peak_contact, np.abs(trace.contact).max(axis=0), out=peak_contact)
            episode_excess.append(reading - trace.limits)
            samples += len(reading)
        if terminated or truncated:
            episodes += 1
            unstable += int(bool(info.get("sim_unstable")))
            outcome = info.get("outcome") or ("success" if info["is_success"] else "failure")
            outcomes[outcome] = outcomes.get(outcome, 0) + 1
            if episode_excess:
                np.maximum(best_excess, sustained_excess(np.concatenate(episode_excess), window), out=best_excess)
            episode_excess = []
            env.reset(seed=seed + episodes)
    if episode_excess:
        np.maximum(best_excess, sustained_excess(np.concatenate(episode_excess), window), out=best_excess)
    env.close()
    return {
        "env_id": env_id, "policy": policy, "grasp": grasp, "limiter": sim.config.limiter, "steps": done_steps,
        "episodes": episodes, "amp_samples": samples, "ft_bandwidth_hz": sim.config.ft_bandwidth_hz,
        "peak_N": dict(zip(AXES, peak.tolist())), "peak_contact_N": dict(zip(AXES, peak_contact.tolist())),
        "sustained_excess_N": dict(zip(AXES, best_excess.tolist())),
        "f_max": dict(zip(AXES, FREE_SPACE_WRENCH)), "sim_unstable": unstable, "outcomes": outcomes,
        "learned_part": "AMP2" if structured else "the whole episode", "target_applies": structured,
        "sustained_window_s": SUSTAINED_WINDOW_S,
        "wall_s": time.perf_counter() - start,
    }


def meets_target(record: dict) -> bool:
    """No peak above f_max and no sustained excess above 1 N (0.1 Nm) on any axis."""
    excess_ok = all(record["sustained_excess_N"][a] <= (1.0 if a in "xyz" else 0.1) for a in AXES)
    peak_ok = all(record["peak_N"][a] <= record["f_max"][a] for a in AXES)
    return excess_ok and peak_ok


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=10_000, help="env steps per (id, policy)")
    parser.add_argument("--ids", nargs="*", default=None, help="env ids (default: every newest id with its own physics)")
    parser.add_argument("--policies", nargs="*", default=list(POLICIES), choices=POLICIES)
    parser.add_argument("--grasp", choices=list(GRASPS), default="rigid",
                        help="the envs' rigid grasp (default) or the opt-in compliant one")
    parser.add_argument("--out", default="force_safety", help="results name")
    args = parser.parse_args()
    records = []
    for env_id in args.ids or soak_ids():
        for policy in args.policies:
            r = soak(env_id, policy, args.steps, grasp=args.grasp)
            r["meets_target"] = meets_target(r)
            records.append(r)
            peak = " ".join(f"{a}={r['peak_N'][a]:.1f}" for a in AXES)
            excess = " ".join(f"{a}={r['sustained_excess_N'][a]:.2f}" for a in AXES)
            verdict = ("ok" if r["meets_target"] else "MISSED") if r["target_applies"] else "no target (6-DoF)"
            print(f"{env_id:28s} {policy:10s} peak {peak} | sustained excess {excess} | unstable {r['sim_unstable']} "
                  f"| {verdict} ({r['wall_s']:.0f} s)", flush=True)
    # a soak of every id replaces every stored record of its grasp (older ids included); with --ids only their own
    # (id, policy), so soaks of a few ids or of each grasp add up
    measured = {(r["env_id"], r["policy"]) for r in records}

    def replaces(stored: dict) -> bool:
        same_grasp = stored.get("grasp", "rigid") == args.grasp
        return same_grasp and (args.ids is None or (stored["env_id"], stored["policy"]) in measured)

    merge_results(args.out, records, replaces, record_git_rev=True)
    print(f"merged {len(records)} records into {args.out}.json (window {SUSTAINED_WINDOW_S} s)")


if __name__ == "__main__":
    main()
