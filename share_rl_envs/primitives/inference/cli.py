"""``share-rl infer-net``: record 6-DoF demonstrations (or read a dataset), infer an MP-Net, write it as YAML.

    share-rl infer-net --demos 20 --connector handd --out net.yaml
    share-rl infer-net --dataset sharerl/handd-6dof/demos-v0 --root data --out net.yaml

Prints a one-line summary of the net. See ``docs/mpnet_inference.md``.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from share_rl_envs.core.validation import positive_int_argument
from share_rl_envs.primitives.inference.demos import DEMONSTRATORS, InferenceError


def _parser() -> argparse.ArgumentParser:
    from share_rl_envs.registration import CONNECTOR_NAMES

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="\n".join(__doc__.split("\n")[2:]))
    parser.add_argument("--out", type=Path, required=True, help="YAML file to write")
    parser.add_argument("--connector", choices=sorted(CONNECTOR_NAMES), default="handd",
                        help="connector variant to demonstrate on (its newest 6-DoF env; default: handd)")
    parser.add_argument("--demos", type=positive_int_argument, default=20,
                        help="successful demonstrations to record (default: 20)")
    parser.add_argument("--demonstrator", choices=DEMONSTRATORS, default="person",
                        help="'person' (SpaceMousePerson: down to contact, search under a light press, push home; "
                             "default) or 'scripted' (the hil expert, which aligns at a hover height)")
    parser.add_argument("--seed", type=int, default=0, help="first reset seed (default: 0)")
    parser.add_argument("--dataset", default=None,
                        help="infer from this Minari dataset of 6-DoF episodes instead of recording (needs --root)")
    parser.add_argument("--root", type=Path, default=None, help="datasets root of --dataset")
    parser.add_argument("--name", default=None, help="the net's name (default: <connector>_inferred)")
    parser.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    return parser


def _write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (a partial file never appears)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def run(args: argparse.Namespace) -> str:
    """Collect or load the demos, infer, write ``args.out``; returns the summary line."""
    from share_rl_envs.primitives.inference import demos_from_dataset, infer_net, record_demos
    from share_rl_envs.registration import env_id

    if args.dataset is not None:
        if args.root is None:
            raise InferenceError("--dataset needs --root, the folder that holds the datasets")
        demos = demos_from_dataset(args.dataset, args.root)
        source = f"Minari dataset {args.dataset} under {args.root}"
        name = args.name or f"{args.dataset.split('/')[1]}_inferred"
    else:
        eid = env_id(args.connector, "6DoF")
        demos = record_demos(eid, args.demos, args.demonstrator, seed=args.seed)
        seeds = [d.seed for d in demos]
        source = (f"{len(demos)} demonstrations on {eid} by the {args.demonstrator!r} demonstrator "
                  f"(share-rl infer-net, reset seeds {seeds[0]}..{seeds[-1]}, failed attempts skipped)")
        name = args.name or f"{args.connector}_inferred"
    result = infer_net(demos, name=name, source=source)
    _write(args.out, result.yaml)
    return result.summary


def main(argv: list[str] | None = None) -> None:
    parser = _parser()
    args = parser.parse_args(argv)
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
