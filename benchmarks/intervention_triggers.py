"""What makes the corrective operator take over a trained SHaRe-RL-family policy: per-trigger counts.

The training intervention rate of SHaRe-RL barely falls on v3 (0.45 -> 0.40 over 20k env steps) while
its deterministic evaluations reach 100 %. This benchmark asks which of the operator's triggers
(:class:`share_rl_envs.hil.operators.ScriptedOperator`) fire on the *final* policy of each finished run,
in the run's own training env (its env version, encoder and image shifts, the corrective operator),
once with actions sampled from the policy as during training (``mode="stochastic"``) and once with
its deterministic action (``mode="deterministic"``). A trigger that fires on the sampled actions but
not on the deterministic ones is the policy's exploration noise, not a failure of what it learned.
The sampled actions are also measured under each older operator version
(:data:`share_rl_envs.hil.operators.CORRECTIVE_OPERATOR_VERSIONS`): what its change was worth.

    python -m benchmarks.intervention_triggers [--rows SHaRe-RL ...] [--run-root runs/table1_v3 ...]
                                               [--profile paper] [--episodes 30] [--jobs 2]

The committed file measured the SHaRe-RL v3 runs corrected by operator version 2 (``runs/table1_v3``)
and by the unversioned operator before it (kept in ``runs/table1_v3_operator1``):
``--run-root runs/table1_v3 runs/table1_v3_operator1 --jobs 2``; then the row with its actor's spread
bounded and the row as it was before:
``--rows SHaRe-RL SHaRe-RL_wide-std --jobs 2`` (SHaRe-RL_std-1 trained the same settings and seeds as the row, step for step).

Merges into ``benchmarks/results/intervention_triggers.json`` (a measured run's stored records, same row,
seed, profile, env id and training operator, are replaced), one record per (run, operator, mode): ``row``,
``seed``, ``profile``, ``env_id``, ``operator`` (the version measured with), ``trained_with_operator``, ``mode``, ``episodes``, ``steps``, ``intervention_rate`` (operator-driven share
of steps), ``corrections_per_episode``, ``triggers`` (trigger -> corrections), ``trigger_steps``
(trigger -> operator-driven steps), ``endings`` (how corrections ended -> count), ``phases`` and
``phase_steps`` (corrections and their steps by where the plug was when they started: ``approach``, above
the slot, or ``in_slot``, 0.5 mm or more into it), ``mean_correction_steps``,
``first_correction_step`` (mean episode step of an episode's first correction), ``success_rate``,
``mean_episode_steps``, ``policy_spread`` (per learned axis, over the steps the policy drove: the share
whose pre-squash Gaussian has a standard deviation above 1, and on those the median |mean| and the mean
chance that a sample has the wrong sign), ``training_intervention_rate`` (the run's last training window, for
comparison) and ``train_git_revs``.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from collections import Counter
from pathlib import Path

import numpy as np
import torch as th

from share_rl.harness.configs import get_profile, get_row
from share_rl.harness.train import RUN_ROOT, record_operator_version, run_dir, run_settings
from share_rl.results import RESULTS_DIR, merge_results
from share_rl_algos.baselines import baseline_class, make_env
from share_rl_envs.hil import InterventionWrapper, ScriptedOperator
from share_rl_envs.hil.operators import CORRECTIVE_OPERATOR_KWARGS, CORRECTIVE_OPERATOR_VERSION, TRIGGERS

ROWS = ("SHaRe-RL",)
MODES = ("stochastic", "deterministic")
#: (operator version, mode) pairs measured per run: the newest operator both ways, and the sampled actions
#: under every older version (what the committed runs trained under).
ARMS = [(CORRECTIVE_OPERATOR_VERSION, m) for m in MODES] + [
    (v, "stochastic") for v in sorted(CORRECTIVE_OPERATOR_KWARGS, reverse=True) if v != CORRECTIVE_OPERATOR_VERSION]
#: Where the plug is when a correction starts: above the slot's top face, or this deep in it (m).
PHASES = ("approach", "in_slot")
IN_SLOT_DEPTH = 0.5e-3
#: A pre-squash standard deviation above this makes the policy's command on an axis close to a coin toss
#: between the limits once its mean is saturated.
WIDE_STD = 1.0
#: Episode seeds of this benchmark start here (+ 1000 * run seed): none of a run's training resets.
SEED_BASE = 50_000


def _intervention_wrapper(env) -> InterventionWrapper:
    layer = env
    while not isinstance(layer, InterventionWrapper):
        if not hasattr(layer, "env"):
            raise TypeError("the training env has no InterventionWrapper: does the row train with interventions?")
        layer = layer.env
    return layer


def _operator(env):
    return _intervention_wrapper(env).operator


def phase_of(depth: float) -> str:
    """Where a plug ``depth`` m below the slot's top face is: ``approach`` (above it) or ``in_slot``."""
    return "in_slot" if depth >= IN_SLOT_DEPTH else "approach"


def _gaussian(model, obs) -> tuple[np.ndarray, np.ndarray] | None:
    """The pre-squash mean and standard deviation of a SAC-family actor at ``obs`` (``None`` for other models)."""
    actor = getattr(model, "actor", None)
    if not hasattr(actor, "get_action_dist_params"):
        return None
    with th.no_grad():
        mean, log_std, _ = actor.get_action_dist_params(model.policy.obs_to_tensor(obs)[0])
    return mean.numpy()[0], log_std.exp().numpy()[0]


def spread_stats(means: np.ndarray, stds: np.ndarray, axes: tuple[str, ...]) -> dict:
    """Per learned axis, over the steps the policy drove: the share with a pre-squash std above
    :data:`WIDE_STD`, and on those the median |mean| and the mean chance that a sample's sign is the
    opposite of the mean's (Gaussian, so the same after the tanh)."""
    out = {}
    for i, axis in enumerate(axes):
        wide = stds[:, i] > WIDE_STD
        flip = np.array([0.5 * math.erfc(abs(m) / (sd * math.sqrt(2.0))) for m, sd in zip(means[wide, i], stds[wide, i])])
        out[axis] = {"wide_share": float(wide.mean()),
                     "median_abs_mean_when_wide": float(np.median(np.abs(means[wide, i]))) if wide.any() else None,
                     "wrong_sign_probability_when_wide": float(flip.mean()) if wide.any() else None}
    return out


def run_mode(model, env, mode: str, episodes: int, seed: int) -> dict:
    """``episodes`` training episodes of ``model`` under the corrective operator; the trigger statistics."""
    th.manual_seed(SEED_BASE + seed)  # the sampled actions, reproducibly
    operator = _operator(env)
    gaussians = []
    steps = driven = successes = 0
    triggers, trigger_steps, endings, phases, phase_steps = Counter(), Counter(), Counter(), Counter(), Counter()
    lengths, firsts, episode_steps = [], [], []
    for i in range(episodes):
        obs, _ = env.reset(seed=SEED_BASE + 1000 * seed + i)
        done, n, depths = False, 0, []
        while not done:
            depths.append(-float(env.unwrapped.sim.tcp_pose6()[2]))  # before the step: the pose the trigger saw
            gaussian = _gaussian(model, obs)
            action, _ = model.predict(obs, deterministic=(mode == "deterministic"))
            obs, _, terminated, truncated, info = env.step(action)
            n += 1
            driven += int(info["intervention"])
            if gaussian is not None and not info["intervention"]:
                gaussians.append(gaussian)
            done = terminated or truncated
        steps += n
        episode_steps.append(n)
        successes += int(bool(info.get("is_success")))
        for c in operator.corrections:
            triggers[c["trigger"]] += 1
            trigger_steps[c["trigger"]] += c["steps"]
            endings[str(c["ended"])] += 1  # "None": still running when the episode ended
            lengths.append(c["steps"])
            phase = phase_of(depths[c["start"]])
            phases[phase] += 1
            phase_steps[phase] += c["steps"]
        if operator.corrections:
            firsts.append(operator.corrections[0]["start"])
    return {"mode": mode, "episodes": episodes, "steps": steps, "intervention_rate": driven / steps,
            "corrections_per_episode": sum(triggers.values()) / episodes,
            "triggers": {t: triggers[t] for t in TRIGGERS}, "trigger_steps": {t: trigger_steps[t] for t in TRIGGERS},
            "endings": dict(sorted(endings.items())),
            "phases": {p: phases[p] for p in PHASES}, "phase_steps": {p: phase_steps[p] for p in PHASES},
            "mean_correction_steps": float(np.mean(lengths)) if lengths else None,
            "first_correction_step": float(np.mean(firsts)) if firsts else None,
            "success_rate": successes / episodes, "mean_episode_steps": float(np.mean(episode_steps)),
            "policy_spread": spread_stats(np.array([g[0] for g in gaussians]), np.array([g[1] for g in gaussians]),
                                          env.unwrapped.action_spec.axes) if gaussians else None}


def measure_run(folder: Path, episodes: int) -> list[dict]:
    """Every arm on the finished run in ``folder`` (``<run root>/<profile>/<row>/s<seed>``), recorded under the
    folder's row: a run moved to the variant that now names its settings is measured as that variant."""
    record = {**json.loads((folder / "result.json").read_text()), "row": folder.parent.name}
    cfg, encoder, version = run_settings(get_row(record["row"]), record)
    model = baseline_class(cfg.learner).load(folder / "model.zip", device="cpu")
    env = make_env(cfg.learner, vision=cfg.vision, training=True, seed=record["seed"], encoder=encoder,
                   interventions=cfg.interventions, image_shifts=cfg.image_shifts, version=version)
    base = {"row": record["row"], "seed": record["seed"], "profile": record["profile"], "env_id": record["env_id"],
            "training_intervention_rate": record.get("final_intervention_rate"),
            "trained_with_operator": record_operator_version(record),
            "train_git_revs": record.get("train_git_revs")}
    out = []
    wrapper = _intervention_wrapper(env)
    for operator, mode in ARMS:
        wrapper.operator = ScriptedOperator("corrective", seed=record["seed"], **CORRECTIVE_OPERATOR_KWARGS[operator])
        stats = {"operator": operator, **run_mode(model, env, mode, episodes, record["seed"])}
        print(f"[{record['row']} s{record['seed']}] operator v{operator}, {mode}: interventions {stats['intervention_rate']:.2f} of steps, "
              f"{stats['corrections_per_episode']:.2f} corrections/episode {stats['triggers']}, "
              f"endings {stats['endings']}, phases {stats['phases']}, spread {stats['policy_spread']}, success {100 * stats['success_rate']:.0f} %", flush=True)
        out.append({**base, **stats})
    env.close()
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", nargs="+", default=list(ROWS),
                        help="rows (or variants) with interventions whose finished runs are measured")
    parser.add_argument("--run-root", type=Path, nargs="+", default=[RUN_ROOT.parent / "table1_v3"],
                        help="one or more run roots; every finished run of the rows under each is measured")
    parser.add_argument("--profile", default="paper")
    parser.add_argument("--seeds", nargs="+", type=int, default=None, help="default: every finished seed")
    parser.add_argument("--episodes", type=int, default=30, help="training episodes per run and mode")
    parser.add_argument("--results-dir", type=Path, default=RESULTS_DIR)
    parser.add_argument("--jobs", type=int, default=1, help="runs measured at a time (cores / jobs torch threads each)")
    args = parser.parse_args(argv)
    try:
        get_profile(args.profile)
    except ValueError as exc:
        parser.error(str(exc))
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    folders = []
    for row in args.rows:
        try:
            cfg = get_row(row)
        except ValueError as exc:
            parser.error(str(exc))
        if not (cfg.trains and cfg.interventions):
            parser.error(f"{row} trains without the corrective operator: nothing to count")
        for root in args.run_root:
            row_root = run_dir(row, 0, args.profile, root).parent
            found = sorted(f for f in row_root.glob("s*") if (f / "result.json").is_file()
                           and (args.seeds is None or int(f.name[1:]) in args.seeds))
            if not found:
                parser.error(f"no finished {row} runs under {row_root}; train them with `share-rl train {row} "
                             f"--seed 0 --profile {args.profile} --run-root {root}`")
            folders += found
    with ProcessPoolExecutor(args.jobs, mp_context=multiprocessing.get_context("spawn"),
                             initializer=th.set_num_threads, initargs=(max(1, (os.cpu_count() or 1) // args.jobs),)) as pool:
        records = [r for measured in pool.map(measure_run, folders, [args.episodes] * len(folders)) for r in measured]
    store(records, args.results_dir)
    print("merged", len(records), "records into", Path(args.results_dir) / "intervention_triggers.json")


def store(records: list[dict], results_dir: Path) -> list[dict]:
    """Merge ``records`` into ``intervention_triggers.json``, replacing the stored records of the runs they measured."""
    measured = {_run_key(r) for r in records}
    return merge_results("intervention_triggers", records, lambda r: _run_key(r) in measured, results_dir)


def _run_key(record: dict) -> tuple:
    """The run a record measured (its stored records are replaced when it is measured again)."""
    return (record["row"], record["seed"], record["profile"], record["env_id"], record.get("trained_with_operator"))


if __name__ == "__main__":
    main()
