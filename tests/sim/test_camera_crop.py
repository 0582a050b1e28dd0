"""v3's local view (share_rl_envs.sim.scene.LOCAL_VIEW, SceneConfig.camera_crop): a crop of the full
wrist view rendered through the camera's intrinsics equals that crop of a large full-view frame,
box-downsampled; ``camera_crop=None`` is v2's full view; bad crops name the problem and the fix."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import share_rl_envs  # noqa: F401
from share_rl_envs.registration import OutdatedEnvWarning
from share_rl_envs.sim.insertion_sim import InsertionSim, SimConfig
from share_rl_envs.sim.scene import LOCAL_VIEW, SceneConfig, check_crop, crop_intrinsics

#: The full frame the crops are cut from: large enough that the box filter, not the render, sets the detail.
FULL_PX = 640
#: AMP2-like TCP positions in the task frame (m): above the slot with an offset, at the mouth, inside.
POSES = [(2e-3, -1e-3, 5e-3), (0.0, 0.0, 0.5e-3), (0.0, 0.0, -8e-3)]
#: A crop away from the centre, in the lower left of the full view.
OFF_CENTRE = (0.3, 0.7, 0.4)


def make_sim(crop) -> InsertionSim:
    return InsertionSim(SimConfig(scene=SceneConfig(camera_crop=crop), limiter="static"))


def box_weights(n_in: int, n_out: int) -> np.ndarray:
    """``(n_out, n_in)``: output pixel i is the mean of the input over [i, i + 1) * n_in / n_out
    (an exact box filter for any factor: partly covered input pixels count by their overlap)."""
    edges = np.arange(n_out + 1) * n_in / n_out
    lo, hi = edges[:-1, None], edges[1:, None]
    pixels = np.arange(n_in)[None, :]
    overlap = np.clip(np.minimum(hi, pixels + 1) - np.maximum(lo, pixels), 0.0, None)
    return overlap / (n_in / n_out)


def crop_of_full_view(full: np.ndarray, crop, size: int = 128) -> np.ndarray:
    """``crop`` ``(u, v, side)`` cut from a square full-view frame and box-downsampled to ``size``."""
    u, v, side = crop
    n = full.shape[0]
    left, top, width = round((u - side / 2) * n), round((v - side / 2) * n), round(side * n)
    assert width / n == pytest.approx(side) and left / n == pytest.approx(u - side / 2), "pick an exact FULL_PX"
    weights = box_weights(width, size)
    patch = full[top:top + width, left:left + width].astype(float)
    rows = np.tensordot(weights, patch, axes=(1, 0))  # (size, width, 3)
    return np.tensordot(rows, weights, axes=(1, 1)).transpose(0, 2, 1)  # (size, size, 3)


@pytest.fixture(scope="module")
def full_sim():
    sim = make_sim(None)
    yield sim
    sim.close()


@pytest.mark.parametrize("crop", [LOCAL_VIEW, OFF_CENTRE], ids=["local_view", "off_centre"])
def test_the_cropped_render_equals_the_downsampled_crop_of_a_large_full_view(full_sim, crop) -> None:
    sim = make_sim(crop)
    u, v, side = crop
    mirrored = (1 - u, 1 - v, side)  # a flipped u/v convention would render this one instead
    for pose in POSES:
        sim.reset(pose)
        full_sim.reset(pose)
        image = sim.render("wrist_cam", 128, 128).astype(float)
        full = full_sim.render("wrist_cam", FULL_PX, FULL_PX)
        assert image.std() > 10, "a blank crop"
        error = np.abs(image - crop_of_full_view(full, crop)).mean()
        assert error < 4.0, f"{crop} at {pose}: {error:.2f} grey levels from the downsampled crop"
        assert np.abs(image - crop_of_full_view(full, mirrored)).mean() > 5 * error + 10
    sim.close()


def test_the_whole_view_as_a_crop_is_the_full_view(full_sim) -> None:
    sim = make_sim((0.5, 0.5, 1.0))
    sim.reset(POSES[0])
    full_sim.reset(POSES[0])
    assert np.abs(sim.render().astype(int) - full_sim.render()).mean() < 0.5
    sim.close()


def test_crop_intrinsics_scale_the_sensor_and_shift_the_principal_point() -> None:
    full = 2 * 0.01 * np.tan(np.radians(55.0) / 2)
    sensor, principal = crop_intrinsics(55.0, LOCAL_VIEW)
    np.testing.assert_allclose(sensor, [0.7 * full, 0.7 * full])
    np.testing.assert_allclose(principal, [0.0, 0.05 * full], atol=1e-15)
    assert crop_intrinsics(55.0, (0.5, 0.5, 1.0)) == ([full, full], [0.0, 0.0])


@pytest.mark.parametrize(
    ("crop", "match"),
    [
        # outside the view: the rule to meet
        ((0.2, 0.55, 0.7), r"camera_crop=\(0.2, 0.55, 0.7\) reaches outside the full view: "
                           r"need side/2 <= u, v <= 1 - side/2"),
        ((0.5, 0.9, 0.3), r"reaches outside the full view: need side/2 <= u, v <= 1 - side/2"),
        # a bad side: its range
        ((0.5, 0.5, 0.0), r"camera_crop side 0.0 must be in \[0.05, 1\] \(a fraction of the full view\)"),
        ((0.5, 0.5, 1.5), r"camera_crop side 1.5 must be in \[0.05, 1\]"),
        ((0.5, 0.5, float("nan")), r"camera_crop=.*three finite numbers"),
        # the wrong type or length: the expected form, an example and the way back to the full view
        (0.7, r"camera_crop=0.7 must be \(u, v, side\) fractions of the full view, e.g. \(0.5, 0.55, 0.7\), "
              r"or None for the full view"),
        ((0.5, 0.5), r"camera_crop=\(0.5, 0.5\) must be \(u, v, side\) fractions .*or None for the full view"),
        ((0.5, 0.5, 0.5, 0.1), r"must be \(u, v, side\) fractions"),
        ("abc", r"camera_crop='abc' must be \(u, v, side\) fractions"),
        ((0.5, None, 0.7), r"must be \(u, v, side\) fractions"),
    ],
)
def test_bad_crops_name_the_problem_and_the_fix(crop, match) -> None:
    with pytest.raises(ValueError, match=match):
        check_crop(crop)
    with pytest.raises(ValueError, match=match):
        SceneConfig(camera_crop=crop)
    with pytest.raises(ValueError, match=match):
        gym.make("ShareRL/HanDD-AMP-v3", camera_crop=crop)


def test_a_nan_centre_and_number_strings_are_refused() -> None:
    with pytest.raises(ValueError, match="camera_crop.*finite"):
        check_crop((float("nan"), 0.5, 0.7))
    with pytest.raises(ValueError, match="camera_crop"):
        check_crop(("0.5", "0.5", "0.5"))


def test_good_crops_come_back_as_floats() -> None:
    assert check_crop(LOCAL_VIEW) == LOCAL_VIEW
    assert check_crop([np.float32(0.5), 0.5, 1]) == (0.5, 0.5, 1.0)
    assert check_crop((0.35, 0.65, 0.7)) == (0.35, 0.65, 0.7)  # touching the edges is inside


def _reset_image(env_id: str, seed: int, **kwargs) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OutdatedEnvWarning)
        env = gym.make(env_id, **kwargs)
    obs, _ = env.reset(seed=seed)
    env.close()
    return obs["image"]


@pytest.mark.parametrize("env_id", ["ShareRL/HanDD-AMP-v3", "ShareRL/Wide-6DoF-v3"])
def test_camera_crop_none_renders_v2s_full_view(env_id: str) -> None:
    old_id = env_id.replace("-v3", "-v2")
    np.testing.assert_array_equal(_reset_image(env_id, 3, camera_crop=None), _reset_image(old_id, 3))


def test_the_v3_image_is_the_local_view_of_v2s() -> None:
    v3 = _reset_image("ShareRL/HanDD-AMP-v3", 3).astype(float)
    v2 = _reset_image("ShareRL/HanDD-AMP-v2", 3)
    assert v3.shape == v2.shape == (128, 128, 3)
    assert np.abs(v3 - v2).mean() > 20, "v3 must not render v2's full view"
    v2_large = _reset_image("ShareRL/HanDD-AMP-v2", 3, image_size=FULL_PX)
    assert np.abs(v3 - crop_of_full_view(v2_large, LOCAL_VIEW)).mean() < 4.0


def test_only_the_image_changed_from_v2() -> None:
    """v3 changes the camera alone: without the image, v2 and v3 roll out the same, bit for bit."""
    actions = np.random.default_rng(0).uniform(-1, 1, (6, 3))
    rollouts = []
    for env_id in ("ShareRL/HanDD-AMP-v2", "ShareRL/HanDD-AMP-v3"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", OutdatedEnvWarning)
            env = gym.make(env_id, vision=False)
        steps = [env.reset(seed=2)[0]] + [env.step(a)[0] for a in actions]
        rollouts.append(steps)
        env.close()
    for old, new in zip(*rollouts):
        for key in old:
            np.testing.assert_array_equal(old[key], new[key])
