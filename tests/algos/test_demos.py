"""Demo loading into a model: any demo count, stored counts checked, encoded-image envs handled."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import share_rl_envs  # noqa: F401
from share_rl_algos import RLPD, DemoOnlineReplayBuffer
from share_rl_algos.common.demos import load_demonstrations, load_scripted_demos
from share_rl_algos.vision import EncodedImageWrapper, SpatialEmbeddingExtractor
from share_rl_algos.vision.features import FEATURE_KEY
from share_rl_envs.hil.generate import generate

NO_VISION = "ShareRL/HanDD-AMP-NoVision-v3"
VISION = "ShareRL/HanDD-AMP-v3"


def _model(env, **kwargs) -> RLPD:
    return RLPD("MultiInputPolicy", env, buffer_size=500, learning_starts=10, batch_size=8,
                replay_buffer_class=DemoOnlineReplayBuffer, **kwargs)


def test_scripted_demos_of_any_count_and_a_stored_count_is_checked(tmp_path) -> None:
    model = _model(gym.make(NO_VISION))
    added = load_scripted_demos(model, NO_VISION, tmp_path, demos=2, vision=False)
    assert added > 0 and model.replay_buffer.demo.size() == added
    again = _model(gym.make(NO_VISION))
    assert load_scripted_demos(again, NO_VISION, tmp_path, demos=2, vision=False) == added, "reused, not regenerated"
    with pytest.raises(ValueError, match=r"holds 2 demos, not the 3 asked for: pass demos=2 .* overwrite=True"):
        load_scripted_demos(_model(gym.make(NO_VISION)), NO_VISION, tmp_path, demos=3, vision=False)
    regenerated = _model(gym.make(NO_VISION))
    assert load_scripted_demos(regenerated, NO_VISION, tmp_path, demos=3, vision=False, overwrite=True) > added
    with pytest.raises(ValueError, match="demos must be an integer >= 1"):
        load_scripted_demos(regenerated, NO_VISION, tmp_path, demos=0)


@pytest.fixture(scope="module")
def vision_demos(tmp_path_factory):
    root = tmp_path_factory.mktemp("vision_demos")
    return root, generate(root, VISION, demos=1)


def test_load_demonstrations_encodes_images_for_an_encoded_image_wrapper(vision_demos) -> None:
    root, summary = vision_demos
    env = EncodedImageWrapper(gym.make(VISION))
    model = _model(env, policy_kwargs={"features_extractor_class": SpatialEmbeddingExtractor})
    added = load_demonstrations(model, summary["dataset_id"], root, env)
    assert added == summary["transitions"] == model.replay_buffer.demo.size()
    features = model.replay_buffer.demo.observations[FEATURE_KEY][:added, 0]
    raw, _ = gym.make(VISION).reset(seed=summary["seeds_tried"][0])
    np.testing.assert_allclose(features[0], env.observation(raw)[FEATURE_KEY], rtol=1e-5, atol=2e-5)


def test_raw_images_into_an_encoded_model_name_the_way_out(vision_demos) -> None:
    root, summary = vision_demos
    env = EncodedImageWrapper(gym.make(VISION))
    model = _model(env, policy_kwargs={"features_extractor_class": SpatialEmbeddingExtractor})
    with pytest.raises(ValueError, match=r"load_scripted_demos\(model, env_id, root, encoder=\.\.\.\)"):
        load_demonstrations(model, summary["dataset_id"], root)
    with pytest.raises(ValueError, match=r"pass encoder="):
        load_scripted_demos(model, VISION, root, demos=1)


def test_generation_holds_the_folder_lock_so_runs_started_together_share_one_dataset(tmp_path, monkeypatch) -> None:
    """share-rl table1 --jobs 2 starts two seeds of a row at once; both find no dataset, one must generate."""
    import fcntl

    import share_rl_envs.hil.generate as gen

    real, held = gen.generate, []

    def generate_checking_the_lock(*args, **kwargs):
        with open(tmp_path / ".generate.lock", "w") as other:
            try:
                fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                held.append(True)
        return real(*args, **kwargs)

    monkeypatch.setattr(gen, "generate", generate_checking_the_lock)
    load_scripted_demos(_model(gym.make(NO_VISION)), NO_VISION, tmp_path, demos=1, vision=False)
    assert held == [True], "another process could have generated into the same folder at the same time"
