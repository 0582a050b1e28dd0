"""What an actor and the learner exchange, and the handshake that checks they run the same code.

A *chunk* is one :meth:`RolloutActor.collect` result: ``n`` consecutive steps of one actor's envs
as stacked arrays plus one info dict per step; every step is tagged with the actor's
``incarnation`` (new for every actor process, so a Ray restart is visible), its env ``slot``, the
``episode`` index and the step index ``t`` within that episode, so the learner can tell complete
episodes from the remains of a dead actor (:class:`~share_rl_algos.distributed.assembler.EpisodeAssembler`).
"""

from __future__ import annotations

import sys
from importlib import metadata
from typing import Any

#: Bumped whenever the chunk layout or the actor's remote methods change.
PROTOCOL_VERSION = 1

#: Keys of a chunk (all arrays have the step count as first dimension, ``infos`` is a list).
CHUNK_KEYS = ("obs", "next_obs", "buffer_actions", "rewards", "dones", "infos", "slot", "episode", "t",
              "policy_version")


class ProtocolMismatchError(RuntimeError):
    """The actor and the learner run different ShareRL versions or protocol versions."""


def package_version() -> str:
    """The installed ``share-rl`` version (``share_rl_algos.__version__`` when not installed)."""
    try:
        return metadata.version("share-rl")
    except metadata.PackageNotFoundError:  # pragma: no cover - running from a plain checkout
        from share_rl_algos import __version__

        return __version__


def handshake_info() -> dict[str, Any]:
    """This process's side of the handshake: package, protocol and Python versions."""
    return {"package": "share-rl", "version": package_version(), "protocol": PROTOCOL_VERSION,
            "python": "{}.{}".format(*sys.version_info[:2])}


def check_compatible(learner: dict[str, Any], actor: dict[str, Any]) -> None:
    """Raise :class:`ProtocolMismatchError` naming both sides when versions differ.

    :param learner: the learner's :func:`handshake_info`.
    :param actor: the actor's :func:`handshake_info`.
    """
    for key in ("version", "protocol", "python"):
        if learner.get(key) != actor.get(key):
            raise ProtocolMismatchError(
                f"actor/learner {key} mismatch: learner has share-rl {learner.get('version')} (protocol "
                f"{learner.get('protocol')}, Python {learner.get('python')}), actor has share-rl "
                f"{actor.get('version')} (protocol {actor.get('protocol')}, Python {actor.get('python')}). "
                "Install the same share-rl version (and Python minor version) on the learner and every actor "
                "node, e.g. `pip install -e '.[distributed]'` from the same commit, then restart the actors.")
