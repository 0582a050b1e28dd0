"""The ``share-rl`` command: one entry point for the package's jobs.

    share-rl train SHaRe-RL --seed 0 --profile quick   # the main job
    share-rl <command> --help                          # each command's arguments

Each command is a module's ``main`` (also runnable as ``python -m <module>``); see :data:`COMMANDS`.
"""

from __future__ import annotations

import importlib
import inspect
import sys

#: command -> (module, function, one-line help)
COMMANDS: dict[str, tuple[str, str, str]] = {
    "train": ("share_rl.harness.train", "main", "train one Table-1 row for one seed (resumable), then evaluate it"),
    "evaluate": ("share_rl.harness.train", "main_evaluate", "redo the final evaluation of a finished run"),
    "table1": ("share_rl.harness.table1", "main", "run every Table-1 row x seed, then write tables and figures"),
    "list": ("share_rl.cli", "list_main", "print the rows, profiles and environment ids"),
    "demos": ("share_rl_envs.hil.generate", "main", "generate scripted demonstrations (a Minari dataset)"),
    "teleop": ("share_rl_envs.hil.teleop", "main", "drive the robot yourself (keyboard or SpaceMouse), record demos"),
    "video": ("share_rl_envs.demo", "main", "render a scripted insertion video (privileged controller)"),
    "distributed": ("share_rl_algos.distributed.train", "main", "actor-learner training on Ray"),
    "pretrain-encoder": ("share_rl_algos.vision.pretrain", "main", "pretrain the ResNet-10 image encoder"),
    "infer-net": ("share_rl_envs.primitives.inference.cli", "main",
                  "infer an MP-Net from 6-DoF demonstrations and write it as YAML"),
}


def usage() -> str:
    width = max(map(len, COMMANDS))
    lines = ["usage: share-rl <command> [arguments]", "",
             "ShareRL: force-aware connector insertion and human-in-the-loop RL (SHaRe-RL).", "", "commands:"]
    lines += [f"  {name:<{width}}  {help_}" for name, (_, _, help_) in COMMANDS.items()]
    lines += ["", "Run `share-rl <command> --help` for a command's arguments."]
    return "\n".join(lines)


def list_main(argv: list[str] | None = None) -> None:
    """``share-rl list``: the Table-1 rows and variants, the profiles and the registered env ids."""
    import argparse

    argparse.ArgumentParser(description="Print the rows, profiles and environment ids").parse_args(argv)
    import share_rl_envs
    from share_rl.harness.configs import PROFILES, ROWS, VARIANT_TABLES

    print("Table-1 rows:")
    for cfg in ROWS.values():
        print(f"  {cfg.row:44s} {cfg.description}")
    print("Variants (benchmarks/ experiments):")
    for table in VARIANT_TABLES:
        for cfg in table.values():
            print(f"  {cfg.row:44s} {cfg.description}")
    print("Profiles:")
    for p in PROFILES.values():
        wall = f", at most {p.wall_budget_s / 60:.0f} min" if p.wall_budget_s else ""
        print(f"  {p.name:12s} {p.total_steps} env steps{wall}, evaluation every {p.eval_every} "
              f"({p.eval_episodes} rollouts), final evaluation {p.final_eval_episodes} rollouts")
    print("Environment ids:")
    for env_id in share_rl_envs.ENV_IDS:
        print(f"  {env_id}")


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(usage())
        return
    if argv[0] in ("-V", "--version"):
        import share_rl

        print(f"share-rl {share_rl.__version__}")
        return
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"share-rl: unknown command {name!r}\n\n{usage()}", file=sys.stderr)
        raise SystemExit(2)
    module, function, _ = COMMANDS[name]
    # argparse names the program after argv[0]: `share-rl train --help` shows "usage: share-rl train ..."
    sys.argv = [f"share-rl {name}", *rest]
    entry = getattr(importlib.import_module(module), function)
    entry(rest) if inspect.signature(entry).parameters else entry()  # a main() without argv reads sys.argv


if __name__ == "__main__":
    main()
