"""``share-rl train --net``: an AMP row trained on another MP-Net than the hand-written one."""

from __future__ import annotations

import json

import gymnasium as gym
import pytest

from share_rl.harness import table1, train
from share_rl_envs.primitives import MPNet, NetSpecError
from share_rl_envs.registration import env_id
from share_rl_envs.tasks.handd_net import handd_net


def _edited_net(seconds: float = 6.0, name: str = "handd_edited") -> MPNet:
    """The hand-written net with AMP2's time limit changed: a net a person edited."""
    data = handd_net().to_dict()
    data["name"] = name
    for primitive in data["primitives"]:
        if primitive.get("action"):
            for stop in primitive["stop"]:
                if stop["type"] == "time_limit":
                    stop["seconds"] = seconds
    return MPNet.from_dict(data)


def test_the_amp_env_runs_the_net_it_is_given():
    env = gym.make(f"share_rl_envs:{env_id('handd', 'AMP')}", vision=False, net=_edited_net(6.0).to_dict())
    assert env.unwrapped.net.name == "handd_edited"
    assert env.unwrapped.horizon == pytest.approx(6.0)  # the learned primitive's own limit
    _, info = env.reset(seed=0)
    assert info["primitive"] == "AMP2_insert"
    default = gym.make(f"share_rl_envs:{env_id('handd', 'AMP')}", vision=False)
    assert default.unwrapped.horizon == pytest.approx(9.0) and default.unwrapped.net.name == "handd"


def test_a_net_without_one_learned_primitive_is_refused():
    data = handd_net().to_dict()
    for primitive in data["primitives"]:
        primitive.pop("action", None)
    with pytest.raises(NetSpecError, match="exactly one learned primitive.*none"):
        gym.make(f"share_rl_envs:{env_id('handd', 'AMP')}", vision=False, net=data)


def test_a_run_on_another_net_has_its_own_folder_demos_and_record(tmp_path, monkeypatch):
    monkeypatch.setattr(train, "DEMO_ROOT", tmp_path / "demos")
    net = _edited_net(6.0)
    record = train.run("SHaRe-RL_no-vision", seed=0, profile="tiny", root=tmp_path, threads=1, net=net)
    folder = tmp_path / "tiny" / "SHaRe-RL_no-vision@handd_edited" / "s0"
    assert json.loads((folder / "result.json").read_text())["net"]["name"] == "handd_edited"
    assert record["net"]["fingerprint"] == train.net_fingerprint(net)
    assert MPNet.from_json(folder / "net.json").to_dict() == net.to_dict()
    demo_folders = [p.name for p in (tmp_path / "demos").iterdir()]
    assert demo_folders == [f"demos_{env_id('handd', 'AMP').split('/')[1]}_handd_edited-{train.net_fingerprint(net)}"]
    assert table1.load_results("tiny", tmp_path) == []  # not a Table-1 run

    with pytest.raises(ValueError, match="another version of net 'handd_edited'.*--restart"):
        train.run("SHaRe-RL_no-vision", seed=0, profile="tiny", root=tmp_path, threads=1, resume=True,
                  net=_edited_net(7.0))
    again = train.run("SHaRe-RL_no-vision", seed=0, profile="tiny", root=tmp_path, threads=1, resume=True, net=net)
    assert again["curve"] == record["curve"]


def test_net_is_for_the_amp_rows_and_a_bad_file_is_named(tmp_path):
    with pytest.raises(ValueError, match="--net is for the AMP rows"):
        train.run("HIL-SERL", seed=0, profile="tiny", root=tmp_path, net=_edited_net())
    with pytest.raises(SystemExit):
        train.main(["SHaRe-RL", "--profile", "tiny", "--net", str(tmp_path / "missing.yaml")])
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    with pytest.raises(SystemExit):
        train.main(["SHaRe-RL", "--profile", "tiny", "--net", str(broken)])


def test_restart_on_an_edited_net_starts_over_and_bad_names_are_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(train, "DEMO_ROOT", tmp_path / "demos")
    train.run("SHaRe-RL_no-vision", seed=0, profile="tiny", root=tmp_path, threads=1, net=_edited_net(6.0))
    again = train.run("SHaRe-RL_no-vision", seed=0, profile="tiny", root=tmp_path, threads=1, restart=True,
                      net=_edited_net(7.0))
    folder = tmp_path / "tiny" / "SHaRe-RL_no-vision@handd_edited" / "s0"
    assert MPNet.from_json(folder / "net.json").to_dict() == _edited_net(7.0).to_dict()
    assert again["net"]["fingerprint"] == train.net_fingerprint(_edited_net(7.0))
    with pytest.raises(ValueError, match="names the run folder"):
        train.run("SHaRe-RL_no-vision", seed=0, profile="tiny", root=tmp_path, net=_edited_net(name="../escape"))
    with pytest.raises(ValueError, match="--net is for the AMP rows"):
        train.run("Human", seed=0, profile="tiny", root=tmp_path, net=_edited_net())
    assert not (tmp_path / "tiny" / "Human@handd_edited").exists()  # refused before any folder is made
