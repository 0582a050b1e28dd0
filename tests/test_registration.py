"""The id table (share_rl_envs/registration.py): one source for the registry, ENV_IDS and env_id()."""

from __future__ import annotations

import gymnasium as gym
import pytest

import share_rl_envs
from share_rl_envs import registration
from share_rl_envs.registration import (
    ALL_ENV_IDS,
    ENV_IDS,
    TABLE,
    VERSIONS,
    OutdatedEnvWarning,
    env_id,
    outdated_version,
    warn_if_outdated,
)


def test_the_package_exports_the_tables_ids() -> None:
    assert share_rl_envs.ENV_IDS == ENV_IDS and share_rl_envs.ALL_ENV_IDS == ALL_ENV_IDS
    assert len(set(ALL_ENV_IDS)) == len(ALL_ENV_IDS) == len(registration.VARIANTS) * len(VERSIONS)
    assert all(i.endswith(f"-v{registration.NEWEST_VERSION}") for i in ENV_IDS)


def test_the_registry_holds_exactly_the_tables_rows() -> None:
    for row in TABLE:
        spec = gym.spec(row.id)
        assert spec.entry_point == row.entry_point and spec.kwargs == row.kwargs


def test_newest_ids_keep_their_published_kwargs() -> None:
    """The newest rows register only the variant's own arguments; v1 rows what restores v1 (results depend on it)."""
    expected = {
        "ShareRL/HanDD-AMP-v2": {}, "ShareRL/HanDD-6DoF-v2": {}, "ShareRL/HanDD-AMP-NoVision-v2": {"vision": False},
        "ShareRL/Wide-AMP-v2": {"connector": "wide"}, "ShareRL/TwinKey-AMP-v2": {"connector": "twin_key"},
        "ShareRL/Wide-6DoF-v2": {"connector": "wide"}, "ShareRL/TwinKey-6DoF-v2": {"connector": "twin_key"},
    }
    assert {row.id: row.kwargs for row in TABLE if row.is_newest} == expected
    v1 = {"ft_bandwidth_hz": None, "force_speed_limit": None, "position_speed_limit": None, "bounded_velocity_lead": False,
          "level_on_approach": False, "paper_cycle_time": False}
    assert {row.id: row.kwargs for row in TABLE if row.version.number == 1}["ShareRL/Wide-AMP-v1"] == {
        "connector": "wide", **v1}


@pytest.mark.parametrize(
    ("args", "kwargs", "expected"),
    [
        (("handd", "AMP"), {}, "ShareRL/HanDD-AMP-v2"),
        (("wide", "6DoF"), {}, "ShareRL/Wide-6DoF-v2"),
        (("twin_key", "AMP"), {"version": 0}, "ShareRL/TwinKey-AMP-v0"),
        (("handd", "AMP"), {"version": 1}, "ShareRL/HanDD-AMP-v1"),
        (("handd", "AMP"), {"vision": False}, "ShareRL/HanDD-AMP-NoVision-v2"),
    ],
)
def test_env_id_builds_registered_ids(args, kwargs, expected) -> None:
    assert env_id(*args, **kwargs) == expected and expected in gym.registry


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        (("hanq", "AMP"), {}, "unknown connector 'hanq'; valid"),
        (("handd", "7DoF"), {}, "unknown structure '7DoF'; valid"),
        (("handd", "AMP"), {"version": 7}, r"unknown version 7; valid: \[0, 1, 2\]"),
        (("wide", "AMP"), {"vision": False}, "pass vision=False to gymnasium.make"),
    ],
)
def test_env_id_rejects_unknown_parts(args, kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        env_id(*args, **kwargs)


def test_the_version_note_states_the_tolerance_the_sim_uses() -> None:
    from share_rl_envs.sim.insertion_sim import SEATED_LATERAL_TOLERANCE

    assert f"within {SEATED_LATERAL_TOLERANCE * 1e3:g} mm of the slot axis" in VERSIONS[1].changes


V1_SETTINGS = dict(VERSIONS[1].kwargs)


def test_outdated_version_is_found_from_the_settings() -> None:
    assert outdated_version({"require_in_slot": False, **V1_SETTINGS}) is VERSIONS[0]
    assert outdated_version({"require_in_slot": True, **V1_SETTINGS}) is VERSIONS[1]
    assert outdated_version({"require_in_slot": True}) is None
    # a partial match is a custom configuration, not an old version
    assert outdated_version({"require_in_slot": True, **V1_SETTINGS, "paper_cycle_time": True}) is None


def test_the_v0_options_on_a_newest_id_warn_too() -> None:
    with pytest.warns(OutdatedEnvWarning, match="behaves as ShareRL/Wide-AMP-v0 .*newest version is ShareRL/Wide-AMP-v2"):
        gym.make("ShareRL/Wide-AMP-v2", require_in_slot=False, **V1_SETTINGS).close()


def test_an_unknown_env_class_gets_a_generic_warning() -> None:
    with pytest.warns(OutdatedEnvWarning, match=r"ShareRL/\*-v0 .*newest version is ShareRL/\*-v2"):
        warn_if_outdated(object, "handd", True, {"require_in_slot": False, **V1_SETTINGS})
