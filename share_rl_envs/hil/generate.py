"""Generate the paper's demonstration data deterministically with the scripted operator.

Writes, under ``--out``:

* the Minari dataset ``sharerl/<env>/demos-v0``: ``--demos`` successful expert episodes
  (the paper: 20 teleoperated demos per variant; failed attempts are retried with the next seed
  and counted in the summary);
* ``classifier_examples.npz``: ``--examples`` positive observations (the plug inserted and
  latched: each demo's final observation) and as many negatives (observations of the same
  demos before insertion, drawn with the seed), for the success classifier lambda(o).
  Keys: ``image`` (N, H, W, 3) uint8 [when the env has vision], ``state``, ``wrench``,
  ``label`` (N,) uint8, plus ``env_id``;
* ``summary.json``: seeds used, success rate of the attempts, mean cycle time.

    python -m share_rl_envs.hil.generate --out data/ [--env ShareRL/HanDD-AMP-v1] [--demos 20]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import numpy as np

import share_rl_envs  # noqa: F401
from share_rl_envs.hil.datasets import Episode, record_episode, write_dataset
from share_rl_envs.hil.intervention import InterventionWrapper
from share_rl_envs.hil.operators import ScriptedOperator


def dataset_id_for(env_id: str, name: str = "demos", version: int = 0) -> str:
    return f"sharerl/{env_id.split('/')[-1].rsplit('-v', 1)[0].lower()}/{name}-v{version}"


def collect_demos(env_id: str, n: int, seed: int = 0, max_attempts: int | None = None,
                  env_kwargs: dict | None = None) -> tuple[list[Episode], list[int]]:
    """``n`` successful expert demos; returns them and every seed tried."""
    env = InterventionWrapper(gym.make(env_id, **(env_kwargs or {})), ScriptedOperator("expert"))
    zero = np.zeros(env.action_space.shape, dtype=np.float32)  # the operator drives every step
    demos, tried = [], []
    attempt = seed
    while len(demos) < n:
        if max_attempts is not None and len(tried) >= max_attempts:
            raise RuntimeError(f"only {len(demos)} of {n} demos succeeded in {len(tried)} attempts")
        episode = record_episode(env, lambda obs: zero, attempt)
        tried.append(attempt)
        if episode.success:
            demos.append(episode)
        attempt += 1
    env.close()
    return demos, tried


def classifier_examples(demos: list[Episode], n: int, seed: int = 0) -> dict:
    """``n`` positives (final observations) and ``n`` negatives (earlier, not yet inserted)."""
    rng = np.random.default_rng(seed)
    if len(demos) < n:
        raise ValueError(f"need at least {n} successful demos for {n} positives, got {len(demos)}")
    positives = [ep.observations[-1] for ep in demos[:n]]
    negatives = []
    for i in range(n):
        ep = demos[i % len(demos)]
        negatives.append(ep.observations[int(rng.integers(0, max(1, len(ep.observations) - 2)))])
    examples = positives + negatives
    data = {k: np.stack([o[k] for o in examples]) for k in examples[0]}
    data["label"] = np.array([1] * n + [0] * n, dtype=np.uint8)
    return data


def generate(out: Path, env_id: str = "ShareRL/HanDD-AMP-v1", demos: int = 20, examples: int = 20,
             seed: int = 0, env_kwargs: dict | None = None) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    episodes, tried = collect_demos(env_id, demos, seed, max_attempts=4 * demos, env_kwargs=env_kwargs)
    dataset_id = dataset_id_for(env_id)
    write_dataset(episodes, dataset_id, out, env_id, description=f"{demos} scripted-operator demos on {env_id}")
    data = classifier_examples(episodes, examples, seed)
    np.savez_compressed(out / "classifier_examples.npz", env_id=np.array(env_id), **data)
    summary = {
        "env_id": env_id, "dataset_id": dataset_id, "demos": demos, "seeds_tried": tried,
        "attempt_success_rate": demos / len(tried),
        "mean_cycle_time_s": float(np.mean([ep.infos[-1]["cycle_time"] for ep in episodes])),
        "transitions": int(sum(len(ep.actions) for ep in episodes)), "classifier_examples": 2 * examples,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def load_classifier_examples(path: str | Path, env_id: str | None = None) -> dict:
    """Load ``classifier_examples.npz``; checks keys and (optionally) the env id."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist; generate it with: python -m share_rl_envs.hil.generate")
    try:
        with np.load(path) as f:
            data = {k: f[k] for k in f.files}
    except Exception as error:
        raise ValueError(f"{path} is unreadable or corrupt ({error}); regenerate it") from error
    missing = {"label", "state", "wrench", "env_id"} - set(data)
    if missing:
        raise ValueError(f"{path} lacks {sorted(missing)}; regenerate it")
    if env_id is not None and str(data["env_id"]) != env_id:
        raise ValueError(f"{path} holds examples of {str(data['env_id'])!r}, not {env_id!r}")
    return data


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("data"))
    parser.add_argument("--env", default="ShareRL/HanDD-AMP-v1")
    parser.add_argument("--demos", type=int, default=20)
    parser.add_argument("--examples", type=int, default=20, help="positives (and as many negatives)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(json.dumps(generate(args.out, args.env, args.demos, args.examples, args.seed), indent=2))


if __name__ == "__main__":
    main()
