"""Generate the paper's demonstration data deterministically with the scripted operator.

Writes, under ``--out``:

* the Minari dataset ``sharerl/<env>/demos-v0``: ``--demos`` successful expert episodes
  (the paper: 20 teleoperated demos per variant; failed attempts are retried with the next seed
  and counted in the summary);
* ``classifier_examples.npz``: ``--examples`` positive observations (the plug inserted and
  latched: each demo's final observation, so at most one per demo; default ``min(20, --demos)``)
  and as many negatives (observations of the same demos before insertion, drawn with the seed),
  for the success classifier lambda(o).
  Keys: ``image`` (N, H, W, 3) uint8 [when the env has vision], ``state``, ``wrench``,
  ``label`` (N,) uint8, plus ``env_id``;
* ``summary.json``: seeds used, success rate of the attempts, mean cycle time.

Everything is written into a hidden staging folder under ``--out`` and renamed into place at the
end (the dataset folder last), so a failure or Ctrl-C leaves no partial output. An existing
output is never replaced without ``--overwrite``.

    python -m share_rl_envs.hil.generate --out data/ [--env ShareRL/HanDD-AMP-v3] [--demos 20] [--overwrite]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import share_rl_envs  # noqa: F401
from share_rl_envs.core.validation import positive_int_argument
from share_rl_envs.hil.datasets import (Episode, minari_hint, move_dataset, record_episode, staging_folder,
                                        write_dataset)
from share_rl_envs.hil.intervention import InterventionWrapper
from share_rl_envs.hil.operators import ScriptedOperator
from share_rl_envs.registration import env_id as registered_id


#: Positives (and as many negatives) for the success classifier when ``examples`` is not given: the paper's 20.
DEFAULT_EXAMPLES = 20
#: File names written beside the dataset under ``--out``.
EXAMPLES_FILE, SUMMARY_FILE = "classifier_examples.npz", "summary.json"
#: The env demonstrated by default: the newest HanDD-AMP id.
DEFAULT_ENV_ID = registered_id("handd", "AMP")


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


def check_counts(demos: int, examples: int | None = None) -> tuple[int, int]:
    """Validated ``(demos, examples)``; ``examples=None`` means ``min(DEFAULT_EXAMPLES, demos)``.

    :raises ValueError: a count below 1 or not an integer, or more positives than demos (each
        positive is one demo's final observation); the message says how to set them.
    """
    if isinstance(demos, bool) or not isinstance(demos, (int, np.integer)) or demos < 1:
        raise ValueError(f"demos must be an integer >= 1, got {demos!r}")
    if examples is None:
        return int(demos), min(DEFAULT_EXAMPLES, int(demos))
    if isinstance(examples, bool) or not isinstance(examples, (int, np.integer)) or examples < 1:
        raise ValueError(f"examples must be an integer >= 1, got {examples!r}")
    if examples > demos:
        raise ValueError(f"--examples {examples} needs at least {examples} demos (each positive is one demo's final, "
                         f"inserted observation), got --demos {demos}: pass --examples {demos} or fewer (leaving it "
                         f"out takes min({DEFAULT_EXAMPLES}, --demos)), or --demos {examples}")
    return int(demos), int(examples)


def classifier_examples(demos: list[Episode], n: int, seed: int = 0) -> dict:
    """``n`` positives (final observations) and ``n`` negatives (earlier, not yet inserted)."""
    rng = np.random.default_rng(seed)
    check_counts(len(demos), n)
    positives = [ep.observations[-1] for ep in demos[:n]]
    negatives = []
    for i in range(n):
        ep = demos[i % len(demos)]
        negatives.append(ep.observations[int(rng.integers(0, max(1, len(ep.observations) - 2)))])
    examples = positives + negatives
    data = {k: np.stack([o[k] for o in examples]) for k in examples[0]}
    data["label"] = np.array([1] * n + [0] * n, dtype=np.uint8)
    return data


def generate(out: str | Path, env_id: str | None = None, demos: int = 20, examples: int | None = None,
             seed: int = 0, env_kwargs: dict | None = None, overwrite: bool = False) -> dict:
    """Generate the demos, classifier examples and summary under ``out`` atomically; returns the summary.

    :param out: output root (the Minari datasets root of the demos).
    :param env_id: the env to demonstrate (default: the newest HanDD-AMP id).
    :param demos: successful demos to record (>= 1).
    :param examples: classifier positives (and as many negatives); ``None`` = ``min(20, demos)``.
    :param seed: first reset seed (failed attempts move on to the next) and the negatives' draw.
    :param env_kwargs: passed to ``gym.make``.
    :param overwrite: replace a dataset already under ``out``; without it one raises ``FileExistsError``.
        The dataset is committed last, so examples or a summary without the dataset beside them are
        leftovers of an interrupted run and are replaced either way.
    :raises FileExistsError: the dataset exists and ``overwrite`` is false (checked before any work, and
        again before the commit, in case another process wrote it meanwhile).
    :raises ValueError: bad counts (see :func:`check_counts`).
    """
    demos, examples = check_counts(demos, examples)
    out = Path(out).resolve()
    env_id = env_id or DEFAULT_ENV_ID
    dataset_id = dataset_id_for(env_id)
    targets = [out / dataset_id, out / EXAMPLES_FILE, out / SUMMARY_FILE]
    exists = ("{} already exists; pass --overwrite (overwrite=True) to replace it and the examples beside it, "
              "or choose another --out").format
    if targets[0].exists() and not overwrite:
        raise FileExistsError(exists(targets[0]))
    with staging_folder(out) as staging:
        episodes, tried = collect_demos(env_id, demos, seed, max_attempts=4 * demos, env_kwargs=env_kwargs)
        write_dataset(episodes, dataset_id, staging, env_id, description=f"{demos} scripted-operator demos on {env_id}")
        data = classifier_examples(episodes, examples, seed)
        np.savez_compressed(staging / EXAMPLES_FILE, env_id=np.array(env_id), **data)
        summary = {
            "env_id": env_id, "dataset_id": dataset_id, "demos": demos, "seeds_tried": tried,
            "attempt_success_rate": demos / len(tried),
            "mean_cycle_time_s": float(np.mean([ep.infos[-1]["cycle_time"] for ep in episodes])),
            "transitions": int(sum(len(ep.actions) for ep in episodes)), "classifier_examples": 2 * examples,
        }
        (staging / SUMMARY_FILE).write_text(json.dumps(summary, indent=2) + "\n")
        # Commit: the old dataset goes first and the new one comes last, so a dataset under ``out``
        # is always complete and matches the examples and summary beside it; a failure on the way
        # removes what this call had already moved in.
        committed = []
        try:
            if targets[0].exists():
                if not overwrite:
                    raise FileExistsError(exists(targets[0]) + " (another process wrote it while this one ran)")
                os.replace(targets[0], staging / "replaced")
            for name in (EXAMPLES_FILE, SUMMARY_FILE):
                os.replace(staging / name, out / name)
                committed.append(out / name)
            move_dataset(staging, dataset_id, out)
        except BaseException:
            for path in committed:
                path.unlink(missing_ok=True)
            raise
    return summary


def load_classifier_examples(path: str | Path, env_id: str | None = None) -> dict:
    """Load ``classifier_examples.npz``; checks keys and (optionally) the env id."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist; generate it with: share-rl demos --out <folder>")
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



def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="The demos are a Minari dataset under --out. To open them with Minari's own API or CLI, point\n"
               "MINARI_DATASETS_PATH at --out, e.g.\n"
               "  MINARI_DATASETS_PATH=data minari show sharerl/handd-amp/demos-v0\n"
               "  MINARI_DATASETS_PATH=data python -c "
               "\"import minari; print(minari.load_dataset('sharerl/handd-amp/demos-v0'))\"\n"
               "or, without the variable: share_rl_envs.hil.datasets.load_dataset(id, root) /\n"
               "share_rl_algos.common.demos.load_demonstrations(model, id, root, env).")
    parser.add_argument("--out", type=Path, default=Path("data"), help="output root (default: data)")
    parser.add_argument("--env", default=DEFAULT_ENV_ID)
    parser.add_argument("--demos", type=positive_int_argument, default=20, help="successful demos to record (default: 20)")
    parser.add_argument("--examples", type=positive_int_argument, default=None,
                        help=f"classifier positives (and as many negatives), at most --demos "
                             f"(default: min({DEFAULT_EXAMPLES}, --demos))")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--overwrite", action="store_true", help="replace an existing dataset and examples under --out")
    args = parser.parse_args(argv)
    try:
        summary = generate(args.out, args.env, args.demos, args.examples, args.seed, overwrite=args.overwrite)
    except (FileExistsError, ValueError) as error:
        parser.exit(2, f"{parser.prog}: error: {error}\n")
    except KeyboardInterrupt:
        print("interrupted: nothing was written", file=sys.stderr)
        raise SystemExit(130) from None
    print(json.dumps(summary, indent=2))
    print(f"load with minari: {minari_hint(args.out, summary['dataset_id'])}")


if __name__ == "__main__":
    main()
