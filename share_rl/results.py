"""One writer for every result file: ``{"machine", "versions", "git_rev", "records"}``.

Results go to :data:`RESULTS_DIR`: ``$SHARE_RL_RESULTS_DIR`` when set, else the checkout's
``benchmarks/results/`` (an editable install from a clone, where results are committed), else
``./results`` in the current folder.
"""

from __future__ import annotations

import fcntl
import json
import os
import platform
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path

_CHECKOUT = Path(__file__).resolve().parents[1]
#: Where a clone's committed results live, relative to the checkout.
RESULTS_SUBDIR = "benchmarks/results"
_PACKAGES = ("share-rl", "mujoco", "numpy", "torch", "gymnasium", "stable-baselines3")


def _default_results_dir() -> Path:
    if os.environ.get("SHARE_RL_RESULTS_DIR"):
        return Path(os.environ["SHARE_RL_RESULTS_DIR"])
    committed = _CHECKOUT / RESULTS_SUBDIR
    return committed if committed.is_dir() else Path("results")


RESULTS_DIR = _default_results_dir()


def machine_info() -> dict:
    """CPU, core count, OS and Python of this machine."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "os": platform.platform(),
        "python": platform.python_version(),
        "mujoco_gl": os.environ.get("MUJOCO_GL"),
    }


def versions() -> dict:
    found = {}
    for name in _PACKAGES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = None
    return found


def git_rev() -> str:
    """Commit of the checkout (``+dirty`` when the tree has uncommitted changes outside
    ``benchmarks/results/``: results written by an earlier benchmark of the same commit are outputs, not
    code); ``"unknown"`` when the package was installed from a wheel rather than a clone."""
    root = _CHECKOUT
    if not (root / ".git").exists():
        return "unknown"
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                                f":(exclude){RESULTS_SUBDIR}"], cwd=root, capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return rev.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def write_results(name: str, records: list[dict], results_dir: Path | None = None, **extra) -> Path:
    """Write ``<results_dir>/<name>.json`` (default ``benchmarks/results/``) and return its path.

    The file is replaced atomically: a run killed mid-write leaves the previous results intact."""
    folder = Path(results_dir) if results_dir is not None else RESULTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.json"
    rev = git_rev()
    if rev.endswith("+dirty"):
        print(f"warning: {path} records a dirty checkout ({rev}); commit first and rerun for a result to commit",
              file=sys.stderr)
    payload = {"machine": machine_info(), "versions": versions(), "git_rev": rev, **extra, "records": records}
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        Path(tmp).write_text(json.dumps(payload, indent=2) + "\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


@contextmanager
def _exclusive(folder: Path, name: str) -> Iterator[None]:
    """Hold ``<folder>/.<name>.json.lock`` (an flock, released when the holder exits or dies)."""
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / f".{name}.json.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield


def stored_records(path: Path) -> list[dict]:
    """The records of a result file, none when it does not exist."""
    return json.loads(path.read_text())["records"] if path.is_file() else []


def same_runs(records: list[dict], keys: tuple[str, ...]) -> Callable[[dict], bool]:
    """A ``replaces`` for :func:`merge_results`: a stored record whose ``keys`` (e.g. row, seed, profile)
    match one of ``records``' is the run they supersede."""
    runs = {tuple(r.get(k) for k in keys) for r in records}
    return lambda stored: tuple(stored.get(k) for k in keys) in runs


def merge_results(name: str, records: list[dict], replaces: Callable[[dict], bool],
                  results_dir: Path | None = None, record_git_rev: bool = False) -> list[dict]:
    """Add ``records`` to ``<results_dir>/<name>.json``, dropping the stored records ``replaces`` picks
    (the runs these supersede); returns the merged records (nothing is written when they are empty).

    Read, merge and write happen under a lock, so benchmarks merging into one file at the same time
    (two ``policy_gain`` runs, say) do not drop each other's records.

    :param record_git_rev: give each record its own ``git_rev``, since the file's names only the last writer's
        commit: a new record without one gets this checkout's, a kept one without one the file's until now (the
        best guess: the commit that last wrote the file); a record that has one keeps it. ``machine`` and
        ``versions`` stay the file's.
    """
    folder = Path(results_dir) if results_dir is not None else RESULTS_DIR
    path = folder / f"{name}.json"
    with _exclusive(folder, name):
        stored = json.loads(path.read_text()) if path.is_file() else {"records": []}
        kept = [r for r in stored["records"] if not replaces(r)]
        if record_git_rev:
            kept = [{"git_rev": stored.get("git_rev", "unknown"), **r} for r in kept]
            rev = git_rev()
            records = [{"git_rev": rev, **r} for r in records]
        merged = kept + list(records)
        if merged:
            write_results(name, merged, folder)
    return merged
