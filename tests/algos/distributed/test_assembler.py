"""Episode staging: only whole episodes are released; remains of dead actors are discarded and counted."""

from __future__ import annotations

import numpy as np

from share_rl_algos.distributed.assembler import EpisodeAssembler


def chunk(incarnation: str, steps: list[tuple[int, int, int, bool]]) -> dict:
    """steps: (slot, episode, t, done)."""
    slot, episode, t, done = (np.array(x) for x in zip(*steps))
    return {"incarnation": incarnation, "slot": slot, "episode": episode, "t": t, "dones": done.astype(bool)}


def lengths(episodes) -> list[int]:
    return [len(rows) for rows in episodes]


def test_episodes_spanning_chunks_are_released_whole() -> None:
    a = EpisodeAssembler()
    assert a.add(0, chunk("x", [(0, 0, 0, False), (0, 0, 1, False)])) == []
    assert a.staged_steps(0) == 2 and a.staged_steps(1) == 0
    out = a.add(0, chunk("x", [(0, 0, 2, True), (0, 1, 0, False)]))
    assert lengths(out) == [3] and [r for _, r in out[0]] == [0, 1, 0]
    assert (a.committed_steps, a.committed_episodes, a.staged_steps()) == (3, 1, 1)


def test_slots_and_actors_are_staged_separately() -> None:
    a = EpisodeAssembler()
    a.add(0, chunk("x", [(0, 0, 0, False), (1, 1, 0, False), (0, 0, 1, True)]))
    out = a.add(1, chunk("y", [(0, 0, 0, True)]))
    assert lengths(out) == [1] and a.committed_steps == 3 and a.staged_steps(0) == 1


def test_restarted_actor_discards_the_partial_episode() -> None:
    a = EpisodeAssembler()
    a.add(0, chunk("old", [(0, 4, 0, False), (0, 4, 1, False)]))
    out = a.add(0, chunk("new", [(0, 0, 0, False), (0, 0, 1, True)]))  # same episode index, new incarnation
    assert lengths(out) == [2]
    assert (a.discarded_steps, a.discarded_episodes) == (2, 1)


def test_gaps_and_orphan_steps_are_discarded() -> None:
    a = EpisodeAssembler()
    a.add(0, chunk("x", [(0, 0, 0, False), (0, 0, 1, False)]))
    assert a.add(0, chunk("x", [(0, 0, 3, False), (0, 0, 4, True)])) == []  # t = 2 never arrived
    assert a.discarded_steps == 2 + 2 and a.committed_steps == 0
    assert a.discard_actor(0) == 0


def test_discard_actor_drops_what_was_staged() -> None:
    a = EpisodeAssembler()
    a.add(0, chunk("x", [(0, 0, 0, False), (1, 1, 0, False)]))
    a.add(1, chunk("y", [(0, 0, 0, False)]))
    assert a.discard_actor(0) == 2 and a.staged_steps() == 1 and a.discarded_episodes == 2
