"""Train (or evaluate) one Table-1 row for one seed: ``share-rl train <row> --seed S``.

    share-rl train SHaRe-RL --seed 0 --profile quick           # the README's main job
    share-rl train SHaRe-RL --seed 0 --profile paper --resume  # continue a killed run
    share-rl list                                              # rows, profiles and env ids

(``python -m share_rl.harness.train`` takes the same arguments.) Everything a run produces lies in
``runs/table1/<profile>/<row>/s<seed>/`` under the current folder (``--run-root`` moves it): the
checkpoint (a killed run continues where it stopped with ``--resume``; ``--restart`` throws it and
the logs away and starts over), ``progress.csv`` (one row per training episode) and TensorBoard
events, both continued across resumes, ``result.json`` once the final evaluation is done (what
``share-rl table1`` collects). ``--net net.yaml`` trains an AMP row on another MP-Net (e.g. one
inferred from demonstrations, docs/mpnet_inference.md) in ``<row>@<net name>/s<seed>/``, which
keeps a copy of the net (``net.json``) and its own generated demos; its record names the net and
Table 1 leaves it out. Ctrl-C (SIGINT) or SIGTERM during training saves a checkpoint and
exits with 130 / 143; a damaged checkpoint stops ``--resume`` with an error naming the file. The
scripted demonstrations a row loads are generated once into ``runs/demos_<env>/``.

Evaluations are deterministic, without interventions, on seeds no training episode uses
(:mod:`share_rl.harness.evaluation`). The intervention rate is the fraction of training steps the
operator drove since the last evaluation.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import hashlib
import json
import os
import re
import sys
import time
from dataclasses import asdict
from pathlib import Path

import share_rl_envs  # noqa: F401  (headless GL first)
import gymnasium as gym
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm

from share_rl.harness.callbacks import OccupancyCallback, PeriodicEval, WallBudget, peak_rss_mb
from share_rl.harness.eval_worker import EvaluationWorker
from share_rl.harness.configs import (PROFILES, ROWS, Profile, RowConfig, algorithm_settings, get_profile,
                                      get_row)
from share_rl.harness.evaluation import controller_policy, evaluate, model_policy
from share_rl.harness.logs import STEP_KEY, resumable_logger
from share_rl.results import git_rev
from share_rl_envs.hil.operators import CORRECTIVE_OPERATOR_VERSION, UNVERSIONED_OPERATOR
from share_rl_envs.primitives import MPNet
from share_rl_algos.baselines import (BASELINES, baseline_class, describe_changes, env_id, learner_settings, make_baseline,
                                      make_env, settings_changes)
from share_rl_algos.common.callbacks import (CheckpointCallback, TaskMetricsCallback, TrainingInterrupted,
                                             has_checkpoint, remove_checkpoint, save_checkpoint, write_atomically)
from share_rl_algos.common.callbacks import resume as resume_checkpoint
from share_rl_algos.common.demos import demo_root_for, load_scripted_demos
from share_rl_algos.vision import load_encoder
from share_rl_algos.vision.resnet import DEFAULT_WEIGHTS

#: Where runs and generated demos go, relative to the current folder.
RUN_ROOT = Path("runs") / "table1"
DEMO_ROOT = Path("runs")
GENERALIZATION_CONNECTORS = ("wide", "twin_key")


def run_dir(row: str, seed: int, profile: str, root: Path = RUN_ROOT, net: MPNet | None = None) -> Path:
    """``<root>/<profile>/<row>/s<seed>``; a run on another MP-Net lies in ``<row>@<net name>``."""
    return Path(root) / profile / (row if net is None else f"{row}@{net.name}") / f"s{seed}"


def net_fingerprint(net: MPNet) -> str:
    """8 hex digits that change with any number of the net (an edited net gets its own demos)."""
    return hashlib.sha256(json.dumps(net.to_dict(), sort_keys=True).encode()).hexdigest()[:8]


def net_env_kwargs(net: MPNet | None) -> dict:
    """What ``make_env`` passes to the AMP env for a run on ``net`` (nothing for the hand-written net)."""
    return {} if net is None else {"net": net.to_dict()}


def _check_net_row(cfg: RowConfig, net: MPNet | None) -> None:
    """A net is for the AMP rows, and its name becomes a folder name."""
    if net is None:
        return
    if not cfg.trains or not cfg.structured:
        raise ValueError(f"row {cfg.row} does not run the MP-Net (it is {'evaluated, not trained' if not cfg.trains else '6-DoF'}); "
                         "--net is for the AMP rows (e.g. SHaRe-RL, SHaRe-BC, SHaRe-RL_PPO)")
    if not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*", net.name):
        raise ValueError(f"net name {net.name!r} names the run folder (<row>@<name>): use letters, digits, '_', '-' "
                         "and '.' (edit the net's `name`)")


def _check_net(cfg: RowConfig, net: MPNet | None, folder: Path) -> None:
    """A folder trained on one net is not resumed on another (its copy, ``net.json``, is written on the first run)."""
    _check_net_row(cfg, net)
    if net is None:
        return
    stored = folder / "net.json"
    if stored.is_file():
        if MPNet.from_json(stored).to_dict() != net.to_dict():
            raise ValueError(f"{folder} was trained on another version of net {net.name!r} (its copy: {stored}); "
                             "pass --restart to start it over on this one, or rename the net")
    else:
        write_atomically(lambda p: p.write_text(net.to_json() + "\n"), stored)


def algo_kwargs(cfg: RowConfig, profile: Profile) -> dict:
    if cfg.learner == "PPO":
        kwargs = {"n_steps": 512, "batch_size": 64}
    else:
        kwargs = {"learning_starts": 100, "buffer_size": profile.total_steps + 1000}
    return {**kwargs, **algorithm_settings(cfg)}


def clear_run(folder: Path) -> None:
    """``--restart``: delete a run's checkpoint, logs, result and net copy (other files, e.g. ``train.log``, stay)."""
    remove_checkpoint(folder)
    for path in [folder / "progress.csv", folder / "result.json", folder / "net.json",
                 *folder.glob("events.out.tfevents.*")]:
        path.unlink(missing_ok=True)


def _flush_log(model: BaseAlgorithm) -> None:
    """Write what was recorded since SB3's last dump (e.g. the last evaluation) as a progress.csv row."""
    if model.logger.name_to_value:
        model.logger.record(STEP_KEY, model.num_timesteps)
        model.logger.dump(model.num_timesteps)


def run_inputs(cfg: RowConfig) -> dict:
    """What a row's model sees that its defaults could change under a run: the env id, the algorithm settings
    the row asks for (its learner's defaults and ``algo_kwargs``), with interventions the corrective
    operator's version (:data:`~share_rl_envs.hil.operators.CORRECTIVE_OPERATOR_VERSIONS`), and with vision
    the frozen encoder's weights and the image shifts (kept in the checkpoint, checked on ``--resume``)."""
    inputs = {"env_id": env_id(cfg.learner, "handd"), "algorithm": algorithm_settings(cfg)}
    if cfg.interventions:
        inputs["operator"] = CORRECTIVE_OPERATOR_VERSION
    if cfg.vision:
        inputs.update(encoder=DEFAULT_WEIGHTS[-1], image_shifts=cfg.image_shifts)
    return inputs


def effective_algorithm(settings: dict) -> dict:
    """A row's algorithm settings as the model sees them: a ``policy_kwargs`` ``log_std_max`` at SB3's own bound is
    dropped (a checkpoint from before the setting trained with that bound and recorded none), and so is an
    empty ``policy_kwargs``."""
    from stable_baselines3.sac.policies import LOG_STD_MAX

    policy = {k: v for k, v in (settings.get("policy_kwargs") or {}).items()
              if not (k == "log_std_max" and v == LOG_STD_MAX)}
    out = {k: v for k, v in settings.items() if k != "policy_kwargs"}
    return {**out, "policy_kwargs": policy} if policy else out


def _check_resumable(cfg: RowConfig, folder: Path, inputs: dict, restart_hint: str) -> None:
    """Refuse to resume a checkpoint whose model was trained on other inputs (a row default changed since)."""
    try:
        stored = json.loads((folder / "state.json").read_text()).get("inputs")
    except (OSError, ValueError):
        return  # resume() names what is wrong with the checkpoint
    if stored is None:  # saved before inputs were recorded: the encoder and image shifts of that time
        stored = {"encoder": LEGACY_ENCODER, "image_shifts": 0} if cfg.vision else {}
    if "operator" in inputs:
        stored.setdefault("operator", UNVERSIONED_OPERATOR)  # saved before the operator was versioned
    # an input the checkpoint predates (e.g. "algorithm") is not checked: what it trained with is unknown
    inputs = {k: v for k, v in inputs.items() if k in stored}
    if "algorithm" in inputs:
        stored["algorithm"], inputs["algorithm"] = (effective_algorithm(stored["algorithm"]),
                                                    effective_algorithm(inputs["algorithm"]))
    changed = settings_changes(stored, inputs)
    if changed:
        what = describe_changes(changed)
        raise ValueError(f"{folder} cannot be resumed: its model was trained on other inputs than row {cfg.row} "
                         f"gives now ({what}). Finish it from the commit it started at (its state.json git_revs), "
                         f"or {restart_hint}")


def train(cfg: RowConfig, seed: int, profile: Profile, folder: Path, resume: bool, progress_bar: bool,
          net: MPNet | None = None, eval_worker: bool = False) -> dict:
    if not resume and has_checkpoint(folder):
        raise FileExistsError(f"{folder} already holds a run; pass --resume to continue it, or --restart to "
                              "start it over")
    inputs = run_inputs(cfg)
    restart_hint = (f"pass --restart to start the run over (share-rl train {cfg.row} --seed {seed} --profile "
                    f"{profile.name} --restart)")
    if resume and has_checkpoint(folder):
        _check_resumable(cfg, folder, inputs, restart_hint)
    encoder = load_encoder() if cfg.vision else None
    env = make_env(cfg.learner, vision=cfg.vision, training=True, seed=seed, encoder=encoder,
                   interventions=cfg.interventions, image_shifts=cfg.image_shifts, **net_env_kwargs(net))
    eval_env = make_env(cfg.learner, vision=cfg.vision, training=False, seed=seed, encoder=encoder,
                        image_shifts=cfg.image_shifts, **net_env_kwargs(net))
    state: dict = {}
    if resume and has_checkpoint(folder):
        way_out = f"{restart_hint}, or delete {folder}"
        model, state = resume_checkpoint(baseline_class(cfg.learner), folder, env, way_out=way_out)
        print(f"[{cfg.row} s{seed}] resumed at {model.num_timesteps} env steps", flush=True)
    else:
        if resume:  # share-rl table1 passes --resume to every run, also to the ones not started yet
            print(f"[{cfg.row} s{seed}] --resume: no checkpoint in {folder} yet, starting a new run", flush=True)
        model = make_baseline(cfg.learner, env, seed=seed, **algo_kwargs(cfg, profile))
        if cfg.demos:
            if not BASELINES[cfg.learner]["demos"]:
                raise ValueError(f"row {cfg.row}: learner {cfg.learner} takes no demos (set demos=0)")
            env_id = env.unwrapped.spec.id.split(":")[-1]
            variant = None if net is None else f"{net.name}-{net_fingerprint(net)}"
            state["demo_transitions"] = load_scripted_demos(model, env_id, demo_root_for(env_id, DEMO_ROOT, variant),
                                                            cfg.demos, cfg.vision, encoder, cfg.image_shifts, seed,
                                                            env_kwargs=net_env_kwargs(net))
    # rows a killed run logged after its checkpoint are dropped: the run redoes those steps
    model.set_logger(resumable_logger(folder, resume_step=model.num_timesteps))
    # every checkout this run trained from (a resumed run may span commits): result provenance
    git_revs: list = state.get("git_revs", [])
    rev = git_rev()  # two git subprocesses: once per (re)start
    if not git_revs or git_revs[-1] != rev:
        git_revs.append(rev)
    history: list = state.get("history", [])
    occupancy: list = [tuple(p) for p in state.get("occupancy", [])]
    metrics = TaskMetricsCallback()
    # the periodic evaluations on the core a run alone leaves idle (the final evaluation stays in place)
    worker = EvaluationWorker(functools.partial(make_env, cfg.learner, vision=cfg.vision, training=False, seed=seed,
                                                image_shifts=cfg.image_shifts, **net_env_kwargs(net)),
                              profile.eval_episodes, seed) if eval_worker else None
    try:
        evaluator = PeriodicEval(f"{cfg.row} s{seed}", eval_env, profile.eval_every, profile.eval_episodes, seed,
                                 metrics, history, state.get("wall_time_s", 0.0), profile.stop_at_success,
                                 worker=worker, pending=state.get("pending_evals"))
        for n in evaluator.resubmit(model):
            print(f"[{cfg.row} s{seed}] the evaluation at {n} env steps was outstanding at the checkpoint of "
                  f"{model.num_timesteps}: dropped", flush=True)

        def extra_state() -> dict:
            # earlier evaluations first; the one of this very step is kept as pending (resubmitted on resume)
            evaluator.flush(before=model.num_timesteps)
            return {"history": history, "occupancy": occupancy, "wall_time_s": evaluator.wall_time(),
                    "demo_transitions": state.get("demo_transitions", 0), "git_revs": git_revs, "inputs": inputs,
                    "pending_evals": evaluator.pending()}

        checkpointer = CheckpointCallback(profile.checkpoint_every, folder, extra_state=extra_state,
                                          handle_signals=True)
        callbacks = [metrics, evaluator, OccupancyCallback(occupancy), checkpointer]
        budget = WallBudget(profile.wall_budget_s, evaluator.wall_time) if profile.wall_budget_s is not None else None
        if budget is not None:
            callbacks.append(budget)
        remaining = profile.total_steps - model.num_timesteps
        # any evaluation: with the worker, later ones may have come back below the target before the stop
        reached = profile.stop_at_success is not None and any(h["success_rate"] >= profile.stop_at_success
                                                               for h in history)
        # a resumed run whose budget is spent trains no further (the callback would still let one step through)
        if remaining > 0 and not reached and not (budget is not None and budget.spent()):
            try:
                model.learn(remaining, callback=callbacks, reset_num_timesteps=False, progress_bar=progress_bar,
                            log_interval=1)
            finally:
                checkpointer.restore_signal_handlers()
                _flush_log(model)
        evaluator.flush()
        _flush_log(model)  # what the last results recorded after learn() returned
    finally:
        if worker is not None:
            worker.close()
    wall = evaluator.wall_time()
    save_checkpoint(model, folder, {**extra_state(), "wall_time_s": wall})

    return {"env_steps": int(model.num_timesteps), "wall_time_s": wall, "curve": history, "train_git_revs": git_revs,
            "inputs": inputs, "algorithm": learner_settings(model),
            "gradient_steps": int(getattr(model, "_n_updates", 0)),
            "occupancy": occupancy, "peak_rss_mb": peak_rss_mb(),
            "final_intervention_rate": history[-1]["intervention_rate"] if history else None,
            **_time_to(history, 0.95), **final_evaluation(cfg, model, seed, profile, encoder, eval_env, net)}


def final_evaluation(cfg: RowConfig, model: BaseAlgorithm, seed: int, profile: Profile, encoder,
                     eval_env: gym.Env, net: MPNet | None = None, version: int | None = None) -> dict:
    """The table's numbers: ``final_eval_episodes`` rollouts; for SHaRe-RL also the unseen connectors."""
    result = evaluate(model_policy(model), eval_env, profile.final_eval_episodes, seed, record_trace=True)
    # a given net is fitted to HanDD (its stop heights are HanDD's depth), the hand-written one adapts per connector
    if cfg.row == "SHaRe-RL" and profile.generalization_episodes and net is None:
        result["generalization"] = []
        for connector in GENERALIZATION_CONNECTORS:
            other = make_env(cfg.learner, vision=cfg.vision, connector=connector, training=False, seed=seed,
                             encoder=encoder, image_shifts=cfg.image_shifts, version=version)
            g = evaluate(model_policy(model), other, profile.generalization_episodes, seed)
            result["generalization"].append({"connector": connector, **g})
    return result


def reevaluate(row: str, seed: int, profile: str, root: Path = RUN_ROOT, net: MPNet | None = None) -> dict:
    """Redo the final evaluation of a finished run from its saved model (after an evaluation fix)."""
    cfg, prof = get_row(row), get_profile(profile)
    folder = run_dir(row, seed, profile, root, net)
    if not (folder / "result.json").is_file():
        raise FileNotFoundError(f"{folder} holds no finished run (result.json) to re-evaluate")
    _check_net(cfg, net, folder)
    record = json.loads((folder / "result.json").read_text())
    if cfg.trains:
        cfg, encoder, version = run_settings(cfg, record)
        model = baseline_class(cfg.learner).load(folder / "model.zip", device="cpu")
        eval_env = make_env(cfg.learner, vision=cfg.vision, training=False, seed=seed, encoder=encoder,
                            image_shifts=cfg.image_shifts, version=version, **net_env_kwargs(net))
        record.update(final_evaluation(cfg, model, seed, prof, encoder, eval_env, net, version),
                      reevaluated_git_rev=git_rev())
    else:
        record.update({k: v for k, v in evaluate_controller(cfg, seed, prof).items() if k != "wall_time_s"})
    return _write_result(folder, record)


#: The encoder weights of runs whose record names none (they predate the field).
LEGACY_ENCODER = "resnet10_handd.pt"


def record_env_version(record: dict) -> int:
    """The env version a run record's ``env_id`` names (``ShareRL/...-v2`` -> 2); records without one predate v1."""
    return int(str(record.get("env_id") or "-v0").rsplit("-v", 1)[-1])


def run_operator_version(interventions: bool, inputs: dict | None) -> int | str | None:
    """The corrective operator's version a run's ``inputs`` (:func:`run_inputs`, as its checkpoint or
    ``result.json`` keeps them) name; ``None`` for a run without interventions,
    :data:`~share_rl_envs.hil.operators.UNVERSIONED_OPERATOR` for one from before the operator was versioned."""
    if not interventions:
        return None
    return (inputs or {}).get("operator", UNVERSIONED_OPERATOR)


def record_operator_version(record: dict) -> int | str | None:
    """:func:`run_operator_version` of a finished run (``record``: its ``result.json``)."""
    return run_operator_version(record.get("config", {}).get("interventions", False), record.get("inputs"))


def run_settings(cfg: RowConfig, record: dict) -> tuple[RowConfig, object, int]:
    """The row config, frozen encoder and env version a finished run trained with (``record``: its
    ``result.json``): a row's defaults (image shifts, the shipped encoder, the newest env) may have changed
    since, its model's inputs did not."""
    from share_rl_envs._assets import asset_path

    cfg = dataclasses.replace(cfg, image_shifts=record.get("config", {}).get("image_shifts", 0))
    encoder = load_encoder(asset_path("weights", record.get("encoder") or LEGACY_ENCODER)) if cfg.vision else None
    return cfg, encoder, record_env_version(record)


def _time_to(history: list[dict], level: float) -> dict:
    for h in history:
        if h["success_rate"] >= level:
            return {"steps_to_95": h["env_steps"], "wall_time_to_95_s": h["wall_time_s"]}
    return {"steps_to_95": None, "wall_time_to_95_s": None}


def evaluate_controller(cfg: RowConfig, seed: int, profile: Profile) -> dict:
    start = time.perf_counter()
    env = make_env("SHaRe-RL", vision=False, training=False, seed=seed)
    policy, env = controller_policy(cfg.controller, env, seed)
    result = evaluate(policy, env, profile.final_eval_episodes, seed, record_trace=True)
    return {"env_steps": 0, "wall_time_s": time.perf_counter() - start, "train_git_revs": [git_rev()], **result}


def run(row: str, seed: int = 0, profile: str = "quick", resume: bool = False, root: Path = RUN_ROOT,
        threads: int = 2, progress_bar: bool = False, restart: bool = False,
        net: MPNet | dict | str | Path | None = None, eval_worker: bool = False) -> dict:
    """Train/evaluate one (row, seed) and write ``result.json`` in its run folder; returns the result.

    :param eval_worker: run the periodic evaluations in a worker process while training goes on
        (:class:`~share_rl.harness.callbacks.PeriodicEval`): for a run alone on the machine, whose second
        core the learner hardly uses.
    :param resume: continue from the run folder's checkpoint (a new run when there is none yet).
    :param restart: delete the run folder's checkpoint and logs first (:func:`clear_run`), start over.
    :param net: train an AMP row on this MP-Net instead of the hand-written one (a net, its dict, or
        YAML/JSON text or path); the run lies in ``<row>@<net name>`` (:func:`run_dir`).
    :raises TrainingInterrupted: SIGINT / SIGTERM during training, after the checkpoint was saved.
    """
    if resume and restart:
        raise ValueError("--resume and --restart exclude each other: continue the run, or start it over")
    cfg, prof = get_row(row), get_profile(profile)
    net = None if net is None else MPNet.load(net)
    _check_net_row(cfg, net)
    th.set_num_threads(threads)
    folder = run_dir(row, seed, profile, root, net)
    folder.mkdir(parents=True, exist_ok=True)
    if restart:
        clear_run(folder)
    _check_net(cfg, net, folder)
    if cfg.trains:
        result = train(cfg, seed, prof, folder, resume, progress_bar, net, eval_worker)
    else:
        result = evaluate_controller(cfg, seed, prof)
    # runs sharing the machine (share-rl table1 --jobs) make each other's wall time longer
    jobs = int(os.environ.get("SHARE_RL_TABLE1_JOBS", "1"))
    record = {"row": row, "seed": seed, "profile": profile, "env_id": env_id(cfg.learner or "SHaRe-RL"),
              "threads": threads, "jobs": jobs, "eval_worker": bool(eval_worker and cfg.trains), "config": asdict(cfg),
              "profile_config": asdict(prof), **result}
    if cfg.trains and cfg.vision:
        record["encoder"] = result.get("inputs", {}).get("encoder", DEFAULT_WEIGHTS[-1])  # the frozen encoder's file
    if net is not None:
        record["net"] = {"name": net.name, "fingerprint": net_fingerprint(net), "net": net.to_dict()}
    return _write_result(folder, record)


def _write_result(folder: Path, record: dict) -> dict:
    write_atomically(lambda p: p.write_text(json.dumps(record) + "\n"), folder / "result.json")
    print(f"[{record['row']} s{record['seed']}] final evaluation: success {100 * record['success_rate']:.0f} % of "
          f"{record['episodes']} rollouts, cycle {record['cycle_time_s']:.2f} s, wall {record['wall_time_s']:.0f} s "
          f"-> {folder / 'result.json'}", flush=True)
    return record


def _run_arguments(parser: argparse.ArgumentParser, threads_help: str = "torch threads (default: 2)",
                   threads_default: int | None = 2) -> None:
    parser.add_argument("row", help=f"a Table-1 row or variant ({', '.join(ROWS)}; `share-rl list` shows all)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--profile", default="quick", help=f"the budget, one of {', '.join(PROFILES)} (default: quick)")
    parser.add_argument("--threads", type=int, default=threads_default, help=threads_help)
    parser.add_argument("--run-root", type=Path, default=RUN_ROOT, help=f"runs folder (default: {RUN_ROOT})")
    parser.add_argument("--net", type=Path, default=None, metavar="NET.yaml",
                        help="train an AMP row on this MP-Net instead of the hand-written one (YAML or JSON, e.g. "
                             "from `share-rl infer-net`); the run lies in <row>@<net name>/")


def _read_net(parser: argparse.ArgumentParser, path: Path | None) -> MPNet | None:
    """``--net``: the net, or a parser error naming the file and what is wrong with it."""
    if path is None:
        return None
    if not path.is_file():
        parser.error(f"--net {path}: no such file (write one with `share-rl infer-net --out {path}`)")
    try:
        return MPNet.load(path)
    except ValueError as exc:  # NetSpecError, YAML/JSON that does not parse
        parser.error(f"--net {path}: {exc}")


def main(argv: list[str] | None = None) -> None:
    """``share-rl train``: train (or, for Human and Random, evaluate) one row for one seed."""
    parser = argparse.ArgumentParser(description="Train one Table-1 row for one seed, evaluate it, write result.json",
                                     epilog="Runs land in <run-root>/<profile>/<row>/s<seed>/. "
                                            "See `share-rl list` for rows and profiles.")
    _run_arguments(parser)
    parser.add_argument("--resume", action="store_true", help="continue from the run folder's checkpoint")
    parser.add_argument("--restart", action="store_true",
                        help="delete the run folder's checkpoint and logs, then start the run over")
    parser.add_argument("--progress-bar", action=argparse.BooleanOptionalAction, default=sys.stdout.isatty(),
                        help="show a progress bar (default: when printing to a terminal)")
    parser.add_argument("--eval-worker", action="store_true",
                        help="run the periodic evaluations in a worker process while training goes on (for a run "
                             "alone on the machine: it uses the core the learner leaves idle)")
    args = parser.parse_args(argv)
    name = f"[{args.row} s{args.seed}]"
    try:
        run(args.row, args.seed, args.profile, args.resume, args.run_root, args.threads, args.progress_bar,
            args.restart, _read_net(parser, args.net), eval_worker=args.eval_worker)
    except (ValueError, FileExistsError, FileNotFoundError) as exc:
        parser.error(str(exc))
    except TrainingInterrupted as stop:
        print(f"{name} interrupted ({stop.signal_name}) at {stop.num_timesteps} env steps: checkpoint saved in "
              f"{stop.path}; continue with --resume", file=sys.stderr, flush=True)
        sys.exit(stop.exit_code)
    except KeyboardInterrupt:  # a second Ctrl-C, or one outside learn() (demo generation, evaluation)
        print(f"{name} interrupted: nothing saved since the last complete checkpoint; continue with --resume",
              file=sys.stderr, flush=True)
        sys.exit(130)


def recorded_threads(row: str, seed: int, profile: str, root: Path = RUN_ROOT, net: MPNet | None = None) -> int:
    """The torch threads a finished run recorded in its ``result.json`` (2 where it recorded none or is missing)."""
    try:
        return int(json.loads((run_dir(row, seed, profile, root, net) / "result.json").read_text()).get("threads") or 2)
    except (OSError, ValueError):
        return 2


def main_evaluate(argv: list[str] | None = None) -> None:
    """``share-rl evaluate``: redo the final evaluation of a finished run from its saved model."""
    parser = argparse.ArgumentParser(description="Redo the final evaluation of a finished run from its saved model "
                                                 "(rewrites its result.json)")
    # an evaluation repeats exactly only at the thread count it ran with (the products sum in another order)
    _run_arguments(parser, "torch threads (default: the count the run recorded, else 2)", None)
    args = parser.parse_args(argv)
    try:
        net = _read_net(parser, args.net)
        th.set_num_threads(args.threads or recorded_threads(args.row, args.seed, args.profile, args.run_root, net))
        reevaluate(args.row, args.seed, args.profile, args.run_root, net)
    except (ValueError, FileNotFoundError) as exc:
        parser.error(str(exc))


if __name__ == "__main__":
    main()
