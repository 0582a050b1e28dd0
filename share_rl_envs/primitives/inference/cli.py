"""``share-rl infer-net``: record 6-DoF demonstrations (or read a dataset), infer an MP-Net, write it as YAML.

    share-rl infer-net --demos 20 --connector handd --out net.yaml
    share-rl infer-net --dataset sharerl/handd-6dof/demos-v0 --root data --out net.yaml

--connector, --demos, --demonstrator and --seed configure the recording; with --dataset nothing is
recorded, so they are refused there. Prints a one-line summary of the net. See ``docs/mpnet_inference.md``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from share_rl_envs.core.validation import positive_int_argument
from share_rl_envs.primitives.inference.demos import DEMONSTRATORS, InferenceError

#: Options that only recording reads, with their defaults (``None`` on the parser: given or not is seen).
RECORDING_DEFAULTS = {"connector": "handd", "demos": 20, "demonstrator": "person", "seed": 0}
#: The form of a dataset id as ``share-rl demos`` and :mod:`share_rl_envs.hil` write it.
DATASET_ID_FORM = "<namespace>/<name>-v<N>, e.g. sharerl/handd-6dof/demos-v0"


def _parser() -> argparse.ArgumentParser:
    from share_rl_envs.registration import CONNECTOR_NAMES

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="\n".join(__doc__.split("\n")[2:]))
    parser.add_argument("--out", type=Path, required=True, help="YAML file to write")
    parser.add_argument("--connector", choices=sorted(CONNECTOR_NAMES), default=None,
                        help="connector variant to demonstrate on (its newest 6-DoF env; default: handd; "
                             "not with --dataset)")
    parser.add_argument("--demos", type=positive_int_argument, default=None,
                        help="successful demonstrations to record (default: 20; not with --dataset)")
    parser.add_argument("--demonstrator", choices=DEMONSTRATORS, default=None,
                        help="'person' (SpaceMousePerson: down to contact, search under a light press, push home; "
                             "default) or 'scripted' (the hil expert, which aligns at a hover height); "
                             "not with --dataset")
    parser.add_argument("--seed", type=int, default=None, help="first reset seed (default: 0; not with --dataset)")
    parser.add_argument("--dataset", default=None,
                        help=f"infer from this Minari dataset of 6-DoF episodes instead of recording (needs --root); "
                             f"its id: {DATASET_ID_FORM}")
    parser.add_argument("--root", type=Path, default=None, help="datasets root of --dataset")
    parser.add_argument("--name", default=None,
                        help="the net's name (default: <connector>_inferred; with --dataset the innermost namespace, "
                             "e.g. handd-6dof_inferred)")
    parser.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    return parser


def _check_options(args: argparse.Namespace) -> str | None:
    """Why the options do not go together (``None`` when they do); fills in the recording defaults."""
    if args.dataset is not None:
        given = [f"--{name}" for name in RECORDING_DEFAULTS if getattr(args, name) is not None]
        if given:
            verb = "configures" if len(given) == 1 else "configure"
            return (f"{', '.join(given)} {verb} recording demonstrations, but --dataset reads recorded "
                    f"episodes instead and would ignore them: drop {' and '.join(given)}, or drop --dataset to record")
    elif args.root is not None:
        return "--root is the datasets root of --dataset; without --dataset the demos are recorded: drop --root"
    for name, default in RECORDING_DEFAULTS.items():
        if getattr(args, name) is None:
            setattr(args, name, default)
    return None


def dataset_net_name(dataset_id: str) -> str:
    """The default name of a net inferred from ``dataset_id``: its innermost namespace, ``_inferred``.

    :raises InferenceError: an id without a namespace (the message names the form and the fix).
    """
    parts = dataset_id.strip("/").split("/")
    if len(parts) < 2:
        raise InferenceError(f"--dataset {dataset_id!r} has no namespace: expected {DATASET_ID_FORM} (the path of "
                             "its folder under --root); pass the full id, or name the net with --name")
    return f"{parts[-2]}_inferred"


def run(args: argparse.Namespace) -> str:
    """Collect or load the demos, infer, write ``args.out``; returns the summary line."""
    from share_rl_envs.primitives.inference import demos_from_dataset, infer_net, record_demos
    from share_rl_envs.registration import env_id

    if args.dataset is not None:
        if args.root is None:
            raise InferenceError("--dataset needs --root, the folder that holds the datasets")
        name = args.name or dataset_net_name(args.dataset)
        demos = demos_from_dataset(args.dataset, args.root)
        source = f"Minari dataset {args.dataset} under {args.root}"
    else:
        eid = env_id(args.connector, "6DoF")
        demos = record_demos(eid, args.demos, args.demonstrator, seed=args.seed)
        seeds = [d.seed for d in demos]
        source = (f"{len(demos)} demonstrations on {eid} by the {args.demonstrator!r} demonstrator "
                  f"(share-rl infer-net, reset seeds {seeds[0]}..{seeds[-1]}, failed attempts skipped)")
        name = args.name or f"{args.connector}_inferred"
    result = infer_net(demos, name=name, source=source)
    result.write(args.out)
    return result.summary


def main(argv: list[str] | None = None) -> None:
    parser = _parser()
    args = parser.parse_args(argv)
    problem = _check_options(args)
    if problem is not None:
        parser.error(problem)
    if args.out.exists() and not args.overwrite:
        parser.exit(2, f"{parser.prog}: error: {args.out} already exists; pass --overwrite to replace it\n")
    try:
        summary = run(args)
    except (InferenceError, FileNotFoundError) as error:
        parser.exit(2, f"{parser.prog}: error: {error}\n")
    except KeyboardInterrupt:
        print("interrupted: nothing was written", file=sys.stderr)
        raise SystemExit(130) from None
    print(summary)


if __name__ == "__main__":
    main()
