"""MP-Net: a validated state machine over primitives, serializable to dict / JSON / YAML."""

from __future__ import annotations

import json
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

from share_rl_envs.primitives.primitive import ActionSpec, Primitive


class NetSpecError(ValueError):
    """A malformed MP-Net specification (the message names the primitive and the fix)."""


@dataclass(frozen=True)
class MPNet:
    """Primitives + outcome-labelled transitions, a start and an optional reset primitive.

    Running a net: enter ``reset`` (if any) at episode start, follow its outcomes
    to ``start`` and onwards; after a primitive's stop condition fires with outcome
    ``o``, the next primitive is ``transitions[name][o]``. Terminal primitives end
    the episode when they stop (they need no outgoing edges).

    :param primitives: the MPs, by unique name.
    :param transitions: ``{primitive: {outcome: next primitive}}``.
    :param start: first primitive of a rollout.
    :param terminal: primitives whose end ends the episode.
    :param reset: optional reset primitive, entered before ``start`` at episode start.
    :param name: net name.
    :raises NetSpecError: unknown names, outcomes without an edge, no reachable
        terminal, unreachable primitives, or learned primitives with different action specs.
    """

    primitives: dict[str, Primitive]
    transitions: dict[str, dict[str, str]]
    start: str
    terminal: tuple[str, ...]
    reset: str | None = None
    name: str = field(default="net", compare=False)

    def __post_init__(self) -> None:
        prims = self.primitives
        if isinstance(prims, (list, tuple)):
            prims = {p.name: p for p in prims}
            object.__setattr__(self, "primitives", prims)
        object.__setattr__(self, "terminal", tuple(self.terminal))
        object.__setattr__(self, "transitions", {k: dict(v) for k, v in self.transitions.items()})
        self._validate()

    # ------------------------------------------------------------------ validation

    def _validate(self) -> None:
        prims, edges = self.primitives, self.transitions
        if not prims:
            raise NetSpecError(f"net {self.name!r} has no primitives")
        for key, prim in prims.items():
            if not isinstance(prim, Primitive) or prim.name != key:
                raise NetSpecError(f"net {self.name!r}: entry {key!r} must be a Primitive named {key!r}")
        names = sorted(prims)

        def known(name: str, what: str) -> None:
            if name not in prims:
                raise NetSpecError(f"net {self.name!r}: {what} {name!r} is not a primitive; known: {names}")

        known(self.start, "start")
        if self.reset is not None:
            known(self.reset, "reset")
        if not self.terminal:
            raise NetSpecError(f"net {self.name!r}: name at least one terminal primitive")
        for name in self.terminal:
            known(name, "terminal")
        for source, outs in edges.items():
            known(source, "transition source")
            for outcome, target in outs.items():
                known(target, f"target of {source!r} --{outcome}-->")
                if outcome not in prims[source].outcomes():
                    raise NetSpecError(
                        f"net {self.name!r}: {source!r} has an edge for outcome {outcome!r}, which none of its stop "
                        f"conditions produces (its outcomes: {list(prims[source].outcomes())})"
                    )
        for name, prim in prims.items():
            if name in self.terminal:
                continue
            missing = [o for o in prim.outcomes() if o not in edges.get(name, {})]
            if missing:
                raise NetSpecError(
                    f"net {self.name!r}: non-terminal {name!r} has no way out for outcome(s) {missing}; add "
                    f"transitions[{name!r}][outcome] or mark it terminal"
                )
        reachable = self._reachable(self.start)
        if not reachable & set(self.terminal):
            raise NetSpecError(f"net {self.name!r}: no terminal primitive {list(self.terminal)} is reachable from start {self.start!r}")
        roots = reachable | (self._reachable(self.reset) if self.reset else set())
        dead = sorted(set(prims) - roots)
        if dead:
            raise NetSpecError(f"net {self.name!r}: primitives {dead} are unreachable from start/reset; remove or connect them")
        specs = {p.action for p in prims.values() if p.action is not None}
        if len(specs) > 1:
            detail = {p.name: p.action.axes for p in prims.values() if p.action is not None}
            raise NetSpecError(
                f"net {self.name!r}: learned primitives disagree on the action spec {detail}; one env has one "
                "action space, so give them identical ActionSpecs"
            )

    def _reachable(self, root: str) -> set[str]:
        seen, queue = {root}, deque([root])
        while queue:
            for target in self.transitions.get(queue.popleft(), {}).values():
                if target not in seen:
                    seen.add(target)
                    queue.append(target)
        return seen

    # ------------------------------------------------------------------ queries

    @property
    def action_spec(self) -> ActionSpec | None:
        """The action spec shared by the learned primitives (``None`` for a scripted net)."""
        for prim in self.primitives.values():
            if prim.action is not None:
                return prim.action
        return None

    @property
    def learned(self) -> tuple[str, ...]:
        return tuple(name for name, p in self.primitives.items() if p.is_learned)

    def next(self, name: str, outcome: str) -> str | None:
        """Successor of ``name`` after ``outcome`` (``None`` when ``name`` is terminal)."""
        if name in self.terminal:
            return None
        return self.transitions[name][outcome]

    # ------------------------------------------------------------------ (de)serialization

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "start": self.start,
            "reset": self.reset,
            "terminal": list(self.terminal),
            "primitives": [p.to_dict() for p in self.primitives.values()],
            "transitions": {k: dict(v) for k, v in self.transitions.items()},
        }

    @classmethod
    def from_dict(cls, data: dict) -> MPNet:
        if not isinstance(data, dict):
            raise NetSpecError(f"an MP-Net spec must be a dict, got {type(data).__name__}")
        missing = {"primitives", "transitions", "start", "terminal"} - set(data)
        if missing:
            raise NetSpecError(f"MP-Net spec is missing {sorted(missing)}")
        try:
            primitives = [Primitive.from_dict(p) for p in data["primitives"]]
        except ValueError as error:
            raise NetSpecError(str(error)) from error
        names = [p.name for p in primitives]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise NetSpecError(f"MP-Net spec has duplicate primitive names {duplicates}")
        return cls(
            primitives={p.name: p for p in primitives},
            transitions=data["transitions"],
            start=data["start"],
            terminal=tuple(data["terminal"]),
            reset=data.get("reset"),
            name=data.get("name", "net"),
        )

    def to_json(self, path: str | Path | None = None) -> str:
        text = json.dumps(self.to_dict(), indent=2)
        if path is not None:
            Path(path).write_text(text + "\n")
        return text

    @classmethod
    def from_json(cls, text_or_path: str | Path) -> MPNet:
        text = _read(text_or_path)
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise NetSpecError(f"MP-Net JSON does not parse: {error}") from error
        return cls.from_dict(data)

    def to_yaml(self, path: str | Path | None = None) -> str:
        text = _yaml().safe_dump(self.to_dict(), sort_keys=False)
        if path is not None:
            Path(path).write_text(text)
        return text

    @classmethod
    def from_yaml(cls, text_or_path: str | Path) -> MPNet:
        yaml = _yaml()
        try:
            data = yaml.safe_load(_read(text_or_path))
        except yaml.YAMLError as error:
            raise NetSpecError(f"MP-Net YAML does not parse: {error}") from error
        return cls.from_dict(data)

    @classmethod
    def load(cls, net: MPNet | dict | str | Path) -> MPNet:
        """A net from a net, its dict, YAML/JSON text or a ``.yaml``/``.yml``/``.json`` path."""
        if isinstance(net, MPNet):
            return net
        if isinstance(net, dict):
            return cls.from_dict(net)
        text = str(net)
        if text.strip().endswith(".json") or text.lstrip().startswith("{"):
            return cls.from_json(net)
        return cls.from_yaml(net)


def _read(text_or_path: str | Path) -> str:
    if isinstance(text_or_path, Path) or (isinstance(text_or_path, str) and "\n" not in text_or_path
                                          and text_or_path.endswith((".json", ".yaml", ".yml"))):
        path = Path(text_or_path)
        if not path.is_file():
            raise FileNotFoundError(f"MP-Net spec file {path} does not exist")
        return path.read_text()
    return str(text_or_path)


def _yaml():
    try:
        import yaml
    except ImportError:
        raise ImportError("YAML MP-Nets need PyYAML: pip install 'share-rl[yaml]' (JSON works without it)") from None
    return yaml
