"""The one table of ShareRL environment ids: every variant in every version ever published.

``share_rl_envs`` registers every row of :data:`TABLE` with Gymnasium on import and exports
:data:`ENV_IDS` (the newest version of each variant) and :data:`ALL_ENV_IDS` (every version) from
it. Old versions stay registered with their own behaviour, as Gymnasium keeps MuJoCo's v2-v5, and
warn at construction (:class:`OutdatedEnvWarning`), naming the newest id and what changed.

Build ids with :func:`env_id` rather than by string formatting::

    env_id("wide", "6DoF")             # 'ShareRL/Wide-6DoF-v3'
    env_id("handd", "AMP", version=0)  # 'ShareRL/HanDD-AMP-v0'

Importing this module is cheap (no MuJoCo): the entry points are strings.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

NAMESPACE = "ShareRL"
#: Task structure -> env class (Gymnasium entry point).
STRUCTURES: Mapping[str, str] = MappingProxyType({
    "AMP": "share_rl_envs.tasks.handd_amp:HanDDAMPEnv",
    "6DoF": "share_rl_envs.tasks.handd_6dof:HanDD6DoFEnv",
})
#: Connector variant (``share_rl_envs.sim.connectors.CONNECTORS``) -> its name in the ids.
CONNECTOR_NAMES: Mapping[str, str] = MappingProxyType({"handd": "HanDD", "wide": "Wide", "twin_key": "TwinKey"})
_DEFAULT_CONNECTOR = "handd"


class OutdatedEnvWarning(UserWarning):
    """An env was built with an old version's behaviour (an old id, or the option that restores it)."""


@dataclass(frozen=True)
class Variant:
    """One task: a connector, a task structure and whether the wrist image is observed.

    :param connector: connector variant, a key of :data:`CONNECTOR_NAMES`.
    :param structure: task structure, a key of :data:`STRUCTURES`.
    :param vision: observe the wrist image (``False`` adds ``-NoVision`` to the name).
    """

    connector: str
    structure: str
    vision: bool = True

    @property
    def name(self) -> str:
        """The id without namespace and version, e.g. ``HanDD-AMP-NoVision``."""
        return f"{CONNECTOR_NAMES[self.connector]}-{self.structure}" + ("" if self.vision else "-NoVision")

    @property
    def kwargs(self) -> dict[str, Any]:
        """Constructor arguments that select this variant (only those that differ from the defaults)."""
        kwargs: dict[str, Any] = {}
        if self.connector != _DEFAULT_CONNECTOR:
            kwargs["connector"] = self.connector
        if not self.vision:
            kwargs["vision"] = False
        return kwargs


@dataclass(frozen=True)
class Version:
    """One published version of every variant.

    :param number: the ``-vN`` suffix.
    :param kwargs: constructor arguments that give this version's behaviour (empty for the newest).
    :param changes: what this version changed from the one before.
    """

    number: int
    changes: str
    kwargs: Mapping[str, Any] = field(default_factory=dict)


#: Every task, in the order the docs list them.
VARIANTS = (
    Variant("handd", "AMP"),
    Variant("handd", "6DoF"),
    Variant("handd", "AMP", vision=False),
    Variant("wide", "AMP"),
    Variant("twin_key", "AMP"),
    Variant("wide", "6DoF"),
    Variant("twin_key", "6DoF"),
)
#: The constructor arguments that give v2's behaviour in a v3 env.
_V2_KWARGS = MappingProxyType({"camera_crop": None})
#: The constructor arguments that give v1's behaviour in a v3 env (and so in every older one).
_V1_KWARGS = MappingProxyType({
    "ft_bandwidth_hz": None,
    "force_speed_limit": None,
    "position_speed_limit": None,
    "bounded_velocity_lead": False,
    "level_on_approach": False,
    "paper_cycle_time": False,
    **_V2_KWARGS,
})
#: Every version, oldest first; the last one is the newest.
VERSIONS = (
    Version(0, "initial release", {"require_in_slot": False, **_V1_KWARGS}),
    Version(1, "success needs the plug inside the slot: at full depth its centre within 1 mm of the slot axis "
               "(SEATED_LATERAL_TOLERANCE in share_rl_envs/sim/insertion_sim.py); v0 also counted a plug pushed "
               "down beside the housing, where no latch is touched, as inserted", dict(_V1_KWARGS)),
    Version(2, "the paper's cycle time (info['cycle_time'] ends at the success condition, a failure counts the "
               "horizon; info['full_cycle_time'] has everything); contact forces bounded at impact: the F/T "
               "reading is a 500 Hz stream through a 200 Hz low-pass, FORCE axes move at most 10 mm/s in free "
               "space, position targets are interpolated at 10 mm/s, velocity targets lead by at most the "
               "contact force, MP1 levels a and b as in the paper's MP-Net", dict(_V2_KWARGS)),
    Version(3, "the wrist image is the paper's local view: a crop of the full wrist view around the plug's tip "
               "and the slot's mouth (share_rl_envs.sim.scene.LOCAL_VIEW, centre (0.5, 0.55), side 0.7), "
               "rendered at 128 x 128 through the camera's intrinsics"),
)
NEWEST_VERSION = VERSIONS[-1].number


@dataclass(frozen=True)
class EnvRegistration:
    """One registered id.

    :param variant: the task.
    :param version: the version.
    """

    variant: Variant
    version: Version

    @property
    def id(self) -> str:
        return f"{NAMESPACE}/{self.variant.name}-v{self.version.number}"

    @property
    def entry_point(self) -> str:
        return STRUCTURES[self.variant.structure]

    @property
    def kwargs(self) -> dict[str, Any]:
        return {**self.variant.kwargs, **self.version.kwargs}

    @property
    def is_newest(self) -> bool:
        return self.version.number == NEWEST_VERSION


#: Every (variant, version) pair: what ``share_rl_envs`` registers.
TABLE = tuple(EnvRegistration(variant, version) for version in VERSIONS for variant in VARIANTS)
#: The newest id of every variant.
ENV_IDS = tuple(row.id for row in TABLE if row.is_newest)
#: Every registered id, every version.
ALL_ENV_IDS = tuple(row.id for row in TABLE)


def env_id(connector: str, structure: str, version: int | None = None, vision: bool = True) -> str:
    """The registered id of a task.

    :param connector: ``"handd"``, ``"wide"`` or ``"twin_key"``.
    :param structure: ``"AMP"`` (learned primitive) or ``"6DoF"`` (unstructured).
    :param version: version number; ``None`` = the newest.
    :param vision: ``False`` picks the ``-NoVision`` variant (only HanDD-AMP has one; elsewhere pass
        ``vision=False`` to ``gymnasium.make``).
    :raises ValueError: naming the valid choices, for an unknown connector, structure, version or variant.
    """
    if connector not in CONNECTOR_NAMES:
        raise ValueError(f"unknown connector {connector!r}; valid: {sorted(CONNECTOR_NAMES)}")
    if structure not in STRUCTURES:
        raise ValueError(f"unknown structure {structure!r}; valid: {sorted(STRUCTURES)}")
    number = NEWEST_VERSION if version is None else version
    if number not in {v.number for v in VERSIONS}:
        raise ValueError(f"unknown version {version!r}; valid: {[v.number for v in VERSIONS]} or None (newest)")
    wanted = Variant(connector, structure, bool(vision))
    for row in TABLE:
        if row.variant == wanted and row.version.number == number:
            return row.id
    names = [v.name for v in VARIANTS]
    raise ValueError(f"no registered variant {wanted.name!r} (registered: {names}); pass vision=False to "
                     "gymnasium.make instead")


def register_all() -> None:
    """Register every row of :data:`TABLE` with Gymnasium (ids already registered are left alone)."""
    from gymnasium.envs.registration import register, registry

    for row in TABLE:
        if row.id not in registry:
            register(id=row.id, entry_point=row.entry_point, kwargs=row.kwargs)


def outdated_version(settings: Mapping[str, Any]) -> Version | None:
    """The old version whose behaviour ``settings`` (constructor arguments) select, or ``None``.

    :param settings: the env's arguments, at least those named in the old versions' ``kwargs``.
    """
    for version in VERSIONS[:-1]:
        if version.kwargs and all(k in settings and settings[k] == v for k, v in version.kwargs.items()):
            return version
    return None


def warn_if_outdated(env_class: type, connector: str, vision: bool, settings: Mapping[str, Any]) -> None:
    """Warn (:class:`OutdatedEnvWarning`) when an env is built with an old version's behaviour.

    The message names the old id, the newest id of the same task and every change since.

    :param env_class: the env's class (its task structure is looked up in :data:`STRUCTURES`).
    :param connector: connector variant name.
    :param vision: whether the env observes the wrist image.
    :param settings: the env's arguments (see :func:`outdated_version`).
    """
    old = outdated_version(settings)
    if old is None:
        return
    structure = _structure_of(env_class)
    if structure is None or connector not in CONNECTOR_NAMES:
        old_id, new_id = f"{NAMESPACE}/*-v{old.number}", f"{NAMESPACE}/*-v{NEWEST_VERSION}"
    else:
        vision = bool(vision) or Variant(connector, structure, False) not in VARIANTS  # NoVision: HanDD-AMP only
        old_id, new_id = env_id(connector, structure, old.number, vision), env_id(connector, structure, None, vision)
    arguments = ", ".join(f"{k}={v!r}" for k, v in old.kwargs.items())
    changes = "; ".join(f"v{v.number}: {v.changes}" for v in VERSIONS if v.number > old.number)
    warnings.warn(f"this env behaves as {old_id} ({arguments}), which is out of date; the newest version is {new_id}. "
                  f"Changed since: {changes}.", OutdatedEnvWarning, stacklevel=2)


def _structure_of(env_class: type) -> str | None:
    """The task structure whose entry point is ``env_class`` or one of its bases (``None`` if none is)."""
    by_entry_point = {entry_point: name for name, entry_point in STRUCTURES.items()}
    for cls in env_class.__mro__:
        name = by_entry_point.get(f"{cls.__module__}:{cls.__qualname__}")
        if name is not None:
            return name
    return None
