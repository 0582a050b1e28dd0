"""Staging of streamed steps until their episode is complete (the fault-tolerance policy).

Steps reach the replay buffer only as **whole episodes**: the learner stages each env slot's
steps and commits them when the step with ``done`` arrives. A step that does not continue the
staged episode (another incarnation of the actor after a restart, another episode, a gap in
``t``) discards what was staged - the remains of an episode whose actor died or whose learner
changed - and a step that starts mid-episode (``t > 0`` with nothing staged) is discarded too.
So a killed actor never leaves half an episode in the buffer; its lost steps are counted.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Hashable


@dataclass
class _Staged:
    incarnation: str
    episode: int
    rows: list[tuple[dict[str, Any], int]] = field(default_factory=list)


class EpisodeAssembler:
    """Stage chunk rows per ``(actor, slot)`` and release complete episodes.

    Counters: ``committed_steps``, ``committed_episodes``, ``discarded_steps``, ``discarded_episodes``.
    """

    def __init__(self) -> None:
        self._staged: dict[Hashable, _Staged] = {}
        self.committed_steps = self.committed_episodes = 0
        self.discarded_steps = self.discarded_episodes = 0

    def staged_steps(self, actor: Hashable | None = None) -> int:
        """Steps waiting for the end of their episode (of one actor, or of all)."""
        return sum(len(s.rows) for k, s in self._staged.items() if actor is None or k[0] == actor)

    def add(self, actor: Hashable, chunk: dict[str, Any]) -> list[list[tuple[dict[str, Any], int]]]:
        """Stage ``chunk``'s steps; return the episodes it completes, each a list of ``(chunk, row)``.

        :param actor: the sending actor's key (its index).
        :param chunk: a :meth:`RolloutActor.collect` result.
        """
        done_episodes = []
        incarnation = chunk["incarnation"]
        for i in range(len(chunk["t"])):
            key = (actor, int(chunk["slot"][i]))
            episode, t = int(chunk["episode"][i]), int(chunk["t"][i])
            staged = self._staged.get(key)
            continues = (staged is not None and staged.incarnation == incarnation and staged.episode == episode
                         and len(staged.rows) == t)
            if not continues:
                self._drop(key)
                if t != 0:  # the start of this episode never reached this learner
                    self.discarded_steps += 1
                    continue
                staged = self._staged[key] = _Staged(incarnation, episode)
            staged.rows.append((chunk, i))
            if bool(chunk["dones"][i]):
                done_episodes.append(staged.rows)
                self.committed_steps += len(staged.rows)
                self.committed_episodes += 1
                del self._staged[key]
        return done_episodes

    def discard_actor(self, actor: Hashable) -> int:
        """Drop everything staged for ``actor`` (it died or reconnected); returns the steps dropped."""
        before = self.discarded_steps
        for key in [k for k in self._staged if k[0] == actor]:
            self._drop(key)
        return self.discarded_steps - before

    def _drop(self, key: Hashable) -> None:
        staged = self._staged.pop(key, None)
        if staged is not None and staged.rows:
            self.discarded_steps += len(staged.rows)
            self.discarded_episodes += 1
