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
from share_rl_envs.sim.scene import LOCAL_VIEW


def test_the_package_exports_the_tables_ids() -> None:
    assert share_rl_envs.ENV_IDS == ENV_IDS and share_rl_envs.ALL_ENV_IDS == ALL_ENV_IDS
    assert len(set(ALL_ENV_IDS)) == len(ALL_ENV_IDS) == len(registration.VARIANTS) * len(VERSIONS)
    assert all(i.endswith(f"-v{registration.NEWEST_VERSION}") for i in ENV_IDS)


def test_the_registry_holds_exactly_the_tables_rows() -> None:
    for row in TABLE:
        spec = gym.spec(row.id)
        assert spec.entry_point == row.entry_point and spec.kwargs == row.kwargs


def test_newest_ids_keep_their_published_kwargs() -> None:
    """The newest rows register only the variant's own arguments; old rows what restores them (results depend on it)."""
    expected = {
        "ShareRL/HanDD-AMP-v3": {}, "ShareRL/HanDD-6DoF-v3": {}, "ShareRL/HanDD-AMP-NoVision-v3": {"vision": False},
        "ShareRL/Wide-AMP-v3": {"connector": "wide"}, "ShareRL/TwinKey-AMP-v3": {"connector": "twin_key"},
        "ShareRL/Wide-6DoF-v3": {"connector": "wide"}, "ShareRL/TwinKey-6DoF-v3": {"connector": "twin_key"},
    }
    assert {row.id: row.kwargs for row in TABLE if row.is_newest} == expected
    v2 = {"camera_crop": None}
    v1 = {"ft_bandwidth_hz": None, "force_speed_limit": None, "position_speed_limit": None, "bounded_velocity_lead": False,
          "level_on_approach": False, "paper_cycle_time": False, **v2}
    kwargs = {row.id: row.kwargs for row in TABLE}
    assert kwargs["ShareRL/Wide-AMP-v2"] == {"connector": "wide", **v2}
    assert kwargs["ShareRL/HanDD-AMP-NoVision-v2"] == {"vision": False, **v2}
    assert kwargs["ShareRL/Wide-AMP-v1"] == {"connector": "wide", **v1}
    assert kwargs["ShareRL/HanDD-6DoF-v0"] == {"require_in_slot": False, **v1}


@pytest.mark.parametrize(
    ("args", "kwargs", "expected"),
    [
        (("handd", "AMP"), {}, "ShareRL/HanDD-AMP-v3"),
        (("wide", "6DoF"), {}, "ShareRL/Wide-6DoF-v3"),
        (("twin_key", "AMP"), {"version": 0}, "ShareRL/TwinKey-AMP-v0"),
        (("handd", "AMP"), {"version": 1}, "ShareRL/HanDD-AMP-v1"),
        (("handd", "AMP"), {"version": 2}, "ShareRL/HanDD-AMP-v2"),
        (("handd", "AMP"), {"version": 2, "vision": False}, "ShareRL/HanDD-AMP-NoVision-v2"),
        (("handd", "AMP"), {"vision": False}, "ShareRL/HanDD-AMP-NoVision-v3"),
    ],
)
def test_env_id_builds_registered_ids(args, kwargs, expected) -> None:
    assert env_id(*args, **kwargs) == expected and expected in gym.registry


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        (("hanq", "AMP"), {}, "unknown connector 'hanq'; valid"),
        (("handd", "7DoF"), {}, "unknown structure '7DoF'; valid"),
        (("handd", "AMP"), {"version": 7}, r"unknown version 7; valid: \[0, 1, 2, 3\]"),
        (("wide", "AMP"), {"vision": False}, "pass vision=False to gymnasium.make"),
    ],
)
def test_env_id_rejects_unknown_parts(args, kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        env_id(*args, **kwargs)


def test_the_version_note_states_the_tolerance_the_sim_uses() -> None:
    from share_rl_envs.sim.insertion_sim import SEATED_LATERAL_TOLERANCE

    assert f"within {SEATED_LATERAL_TOLERANCE * 1e3:g} mm of the slot axis" in VERSIONS[1].changes


def test_the_v3_version_note_states_the_local_view_the_scene_uses() -> None:
    u, v, side = LOCAL_VIEW
    assert f"LOCAL_VIEW, centre ({u:g}, {v:g}), side {side:g}" in VERSIONS[3].changes


V1_SETTINGS = dict(VERSIONS[1].kwargs)
V2_SETTINGS = dict(VERSIONS[2].kwargs)
#: What a newest env passes when built with its defaults (warn_if_outdated sees these).
NEWEST_SETTINGS = {"require_in_slot": True, "ft_bandwidth_hz": 200.0, "force_speed_limit": 0.01,
                   "position_speed_limit": 0.01, "bounded_velocity_lead": True, "level_on_approach": True,
                   "paper_cycle_time": True, "camera_crop": LOCAL_VIEW}


def test_outdated_version_is_found_from_the_settings() -> None:
    assert outdated_version({"require_in_slot": False, **V1_SETTINGS}) is VERSIONS[0]
    assert outdated_version({"require_in_slot": True, **V1_SETTINGS}) is VERSIONS[1]
    assert outdated_version({**NEWEST_SETTINGS, **V2_SETTINGS}) is VERSIONS[2]
    assert outdated_version(NEWEST_SETTINGS) is None
    assert outdated_version({"require_in_slot": True, "camera_crop": LOCAL_VIEW}) is None
    # a partial match is a custom configuration, not an old version
    partial = {**NEWEST_SETTINGS, **V1_SETTINGS, "paper_cycle_time": True, "camera_crop": LOCAL_VIEW}
    assert outdated_version(partial) is None


def test_the_v0_options_on_a_newest_id_warn_too() -> None:
    with pytest.warns(OutdatedEnvWarning, match="behaves as ShareRL/Wide-AMP-v0 .*newest version is ShareRL/Wide-AMP-v3"):
        gym.make("ShareRL/Wide-AMP-v3", require_in_slot=False, **V1_SETTINGS).close()


def test_the_full_view_on_a_newest_id_warns_as_v2() -> None:
    with pytest.warns(OutdatedEnvWarning, match=r"behaves as ShareRL/HanDD-AMP-v2 \(camera_crop=None\).*newest version "
                                                r"is ShareRL/HanDD-AMP-v3\. Changed since: v3: the wrist image is the "
                                                r"paper's local view"):
        gym.make("ShareRL/HanDD-AMP-v3", camera_crop=None).close()


def test_an_unknown_env_class_gets_a_generic_warning() -> None:
    with pytest.warns(OutdatedEnvWarning, match=r"ShareRL/\*-v0 .*newest version is ShareRL/\*-v3"):
        warn_if_outdated(object, "handd", True, {"require_in_slot": False, **V1_SETTINGS})
