"""MP-Net inference from 6-DoF demonstrations: the paper's structure on every connector, YAML, errors, the env hook.

The demos come from :class:`SpaceMousePerson` (a model of a person with a SpaceMouse, not tuned
to any net), 20 per connector as in the paper. Tolerances of the structure test, and why:

* approach: the primitive entered just before the learned one, in free space (no FORCE axis), z
  VELOCITY down at 3-20 mm/s (a careful move towards a surface; the env's bound is 20 mm/s), the
  other axes held; it ends on contact: the F/T z reading above 1-5 N (above the reading's noise,
  below the press) or, where the reading barely rises at first touch (a plug skimming the housing),
  z below a height within 2 mm of the housing's top face;
* search: the only learned primitive, learning exactly x, y and c with symmetric bounds from the
  demos (5-25 mm/s, 0.2-1.0 rad/s), z FORCE pushing down by 1-6 N (the demos' contact order: the
  5 N contact limit caps what a velocity press can push), a and b held; it ends when z sinks below
  0.3-4 mm under the housing's top face (the plug drops into the slot; the chamfer is 1 mm) or by
  the learned termination, and has a 2-15 s time limit;
* what follows success: the search's exit leads to a primitive that moves z down (VELOCITY or
  FORCE) and stops when the plug latches, leading to a terminal primitive.
"""

from __future__ import annotations

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

from share_rl_envs.primitives import ForceThreshold, MPNet, PoseThreshold, Success, TimeLimit
from share_rl_envs.primitives.inference import (
    Demo,
    InferenceConfig,
    InferenceError,
    SpaceMousePerson,
    infer_net,
    record_demos,
)
from share_rl_envs.primitives.inference.demos import demos_from_episodes
from share_rl_envs.primitives.inference.env import InferredNetEnv
from share_rl_envs.registration import env_id
from share_rl_envs.tasks.oracles import AMPOracle

CONNECTORS = ("handd", "wide", "twin_key")
N_DEMOS = 20


@pytest.fixture(scope="module")
def demos() -> dict[str, list[Demo]]:
    return {c: record_demos(env_id(c, "6DoF"), N_DEMOS, "person", seed=0) for c in CONNECTORS}


@pytest.fixture(scope="module")
def results(demos):
    return {c: infer_net(d, name=f"{c}_inferred", source=f"test, {c}") for c, d in demos.items()}


def _leaves(condition):
    return getattr(condition, "conditions", (condition,))


def _stops(prim, kind):
    return [leaf for c in prim.stop for leaf in _leaves(c) if isinstance(leaf, kind)]


def _successor(net: MPNet, name: str) -> str:
    """Where ``name`` goes on its one outcome that is neither a timeout nor success."""
    targets = {o: t for o, t in net.transitions[name].items() if o not in ("timeout", "latched")}
    assert len(targets) == 1, f"{name} should have one way on, has {net.transitions[name]}"
    return next(iter(targets.values()))


@pytest.mark.parametrize("connector", CONNECTORS)
def test_inferred_net_has_the_papers_structure(results, connector) -> None:
    _check_structure(results[connector])


@pytest.mark.slow
@pytest.mark.parametrize("seed", [100, 200, 300])
@pytest.mark.parametrize("connector", CONNECTORS)
def test_structure_holds_on_other_seeds(connector, seed) -> None:
    _check_structure(infer_net(record_demos(env_id(connector, "6DoF"), N_DEMOS, "person", seed=seed)))


def _check_structure(result) -> None:
    net = result.net
    assert len(net.learned) == 1, result.summary
    search = net.primitives[net.learned[0]]
    spec = search.action
    # the search: x, y and c learned under a z push of a few N
    assert spec.axes == ("x", "y", "c"), result.summary
    assert spec.low == tuple(-h for h in spec.high)
    assert 5e-3 <= spec.high[0] <= 25e-3 and 5e-3 <= spec.high[1] <= 25e-3
    assert 0.2 <= spec.high[2] <= 1.0
    assert search.modes[2] == "force" and -6.0 <= search.setpoint[2] <= -1.0, result.summary
    assert search.modes[3:5] == ("position", "position")
    sinks = [c for c in _stops(search, PoseThreshold) if c.axis == "z" and c.direction == "below"]
    assert sinks and -4e-3 <= sinks[0].value <= -0.3e-3, result.summary
    limits = _stops(search, TimeLimit)
    assert limits and 2.0 <= limits[0].seconds <= 15.0
    # the approach: free space, z down, ends on contact
    before = [name for name, edges in net.transitions.items() if net.learned[0] in edges.values()]
    assert len(before) == 1
    approach = net.primitives[before[0]]
    assert "force" not in approach.modes and approach.action is None
    assert approach.modes[2] == "velocity" and -20e-3 <= approach.setpoint[2] <= -3e-3
    assert all(approach.modes[i] == "position" and approach.setpoint[i] is None for i in (0, 1, 5))
    touch = [c for c in _stops(approach, ForceThreshold) if c.axis == "z" and c.direction == "above"]
    near_top = [c for c in _stops(approach, PoseThreshold) if c.axis == "z" and abs(c.value) <= 2e-3]
    assert (touch and 1.0 <= touch[0].threshold <= 5.0) or near_top, result.summary
    # every primitive before the approach stays in free space too (e.g. levelling a and b)
    name = net.start
    while name != before[0]:
        assert "force" not in net.primitives[name].modes and net.primitives[name].action is None
        name = _successor(net, name)
    # what follows success: z goes on down and the net ends when the plug latches
    after = net.primitives[_successor(net, search.name)]
    z_down = (after.modes[2] == "velocity" and after.setpoint[2] < 0) or (after.modes[2] == "force" and after.setpoint[2] < 0)
    assert z_down and after.action is None, result.summary
    assert _stops(after, Success) and net.transitions[after.name]["latched"] in net.terminal


def test_yaml_round_trips_and_explains_its_numbers(results, tmp_path) -> None:
    result = results["handd"]
    path = result.write(tmp_path / "net.yaml")
    loaded = MPNet.from_yaml(path)
    assert loaded == result.net
    assert MPNet.from_yaml(loaded.to_yaml()) == loaded
    text = path.read_text()
    for name in result.net.primitives:
        assert f"# {name}:" in text, f"no comment block explains {name}"
    search = result.net.learned[0]
    block = text.split(f"# {search}:")[1].split("- name:")[0]
    assert "learned - the demos disagree" in block and "force" in block and "time limit" in block
    # a person edits a number; the net still loads, with the edit
    force = result.net.primitives[search].setpoint[2]
    edited = text.replace(f"setpoint: [0.0, 0.0, {force}, ", "setpoint: [0.0, 0.0, -2.0, ", 1)
    assert MPNet.from_yaml(edited).primitives[search].setpoint[2] == -2.0
    assert result.summary.startswith("handd_inferred (20 demos): ") and "\n" not in result.summary


def test_inferred_net_inserts_in_the_amp_env(results) -> None:
    """The env hook runs the inferred net; a privileged controller on its learned axes inserts with it, every time.

    Each rollout latched within 19 steps, a third of the learned primitive's 5.9-8.3 s limit (30 of 30 per
    connector on reset seeds 100-129 when this was written), so all ten here must latch.
    """
    for connector in CONNECTORS:
        env = InferredNetEnv(net=results[connector].yaml, connector=connector, vision=False)
        assert env.action_space.shape == (3,) and env.unwrapped.action_spec.axes == ("x", "y", "c")
        policy, outcomes = AMPOracle(env), []
        for seed in range(10):
            obs, info = env.reset(seed=100 + seed)
            assert info["primitive"] == results[connector].net.learned[0]
            done = False
            while not done:
                obs, _, terminated, truncated, info = env.step(policy(obs))
                done = terminated or truncated
            outcomes.append(info["outcome"])
        env.close()
        assert outcomes == ["latched"] * 10, (connector, outcomes)


def test_inferred_net_env_times_out_and_pickles(results) -> None:
    net = results["handd"].net
    env = InferredNetEnv(net=net, connector="handd", vision=False)
    limit = next(c.seconds for c in net.primitives[net.learned[0]].stop if isinstance(c, TimeLimit))
    env.reset(seed=1)
    steps, done = 0, False
    while not done:
        _, _, terminated, truncated, info = env.step(np.zeros(3, np.float32))
        steps, done = steps + 1, terminated or truncated
    assert truncated and not terminated and info["outcome"] == "timeout"
    assert steps == round(limit / 0.1)
    assert pickle.loads(pickle.dumps(env)).net == net
    env.close()


def test_episodes_without_pose_give_the_same_structure(demos) -> None:
    """From recorded episodes (what a Minari dataset holds), the pose derived from the dense reward and commands."""
    eid = env_id("handd", "6DoF")
    env = gym.make(eid, vision=False)
    derived = demos_from_episodes([d.episode for d in demos["handd"]], env)
    env.close()
    assert {d.pose_source for d in derived} == {"derived"}
    z_error = max(float(np.max(np.abs(a.pose[:, 2] - b.pose[:, 2]))) for a, b in zip(derived, demos["handd"]))
    assert z_error < 1e-6
    net = infer_net(derived).net
    search = net.primitives[net.learned[0]]
    assert search.action.axes == ("x", "y", "c") and search.modes[2] == "force"


def test_minari_dataset_round_trip(demos, tmp_path) -> None:
    pytest.importorskip("minari")
    from share_rl_envs.hil.datasets import write_dataset
    from share_rl_envs.primitives.inference import demos_from_dataset

    eid = env_id("handd", "6DoF")
    write_dataset([d.episode for d in demos["handd"][:10]], "sharerl/handd-6dof/person-v0", tmp_path, eid)
    loaded = demos_from_dataset("sharerl/handd-6dof/person-v0", tmp_path)
    assert len(loaded) == 10 and all(d.success for d in loaded)
    np.testing.assert_allclose(loaded[0].command, demos["handd"][0].command, atol=1e-6)
    assert infer_net(loaded).net.action_spec.axes[0] == "x"


def test_scripted_expert_aligns_in_free_space() -> None:
    """Why the person demonstrator exists: the hil expert's search happens above the housing, with nothing pushed."""
    result = infer_net(record_demos(env_id("handd", "6DoF"), N_DEMOS, "scripted", seed=0))
    phase = result.learned_phase
    assert phase is not None and not phase.contact
    assert "force" not in result.net.primitives[result.net.learned[0]].modes


# ---------------------------------------------------------------------- bad input

def _free_demo(steps: int = 30, success: bool = True, seed: int = 0) -> Demo:
    """A plug moved down in free space only: no reading above the noise."""
    rng = np.random.default_rng(seed)
    command = np.zeros((steps, 6))
    command[:, 2] = -5e-3
    pose = np.zeros((steps + 1, 6))
    pose[:, 2] = 0.01 + np.concatenate([[0.0], np.cumsum(command[:, 2] * 0.1)])
    wrench = rng.normal(0.0, 0.2, (steps + 1, 6))
    return Demo(pose, np.zeros((steps + 1, 6)), wrench, command, success, seed=seed)


def test_no_demonstrations_is_a_clear_error() -> None:
    for empty in ([], None):
        with pytest.raises(InferenceError, match=r"no demonstrations.*record_demos|share-rl infer-net"):
            infer_net(empty)


def test_demonstrations_without_contact_are_a_clear_error() -> None:
    with pytest.raises(InferenceError, match=r"touches anything.*contact threshold.*press the plug"):
        infer_net([_free_demo(seed=s) for s in range(5)])


def test_failed_or_too_few_demonstrations_are_clear_errors() -> None:
    with pytest.raises(InferenceError, match=r"none of the 4 demonstrations latched.*successful"):
        infer_net([_free_demo(success=False, seed=s) for s in range(4)])
    with pytest.raises(InferenceError, match=r"only 2 successful demonstrations.*at least 3"):
        infer_net([_free_demo(seed=s) for s in range(2)])
    with pytest.raises(InferenceError, match=r"not a Demo.*demos_from_episodes"):
        infer_net([{"pose": []}] * 3)


def test_malformed_demo_arrays_are_named() -> None:
    with pytest.raises(InferenceError, match=r"Demo.pose must have shape \(11, 6\)"):
        Demo(np.zeros((5, 6)), np.zeros((11, 6)), np.zeros((11, 6)), np.zeros((10, 6)), True)
    with pytest.raises(InferenceError, match=r"NaN"):
        Demo(np.full((11, 6), np.nan), np.zeros((11, 6)), np.zeros((11, 6)), np.zeros((10, 6)), True)


def test_amp_envs_are_refused_for_recording() -> None:
    with pytest.raises(InferenceError, match=r"6DoF"):
        record_demos(env_id("handd", "AMP"), 1)
    env = gym.make(env_id("handd", "AMP"), vision=False)
    with pytest.raises(InferenceError, match=r"6-DoF"):
        demos_from_episodes([], env)
    env.close()


def test_config_is_checked() -> None:
    with pytest.raises(ValueError, match="unknown axis 'w'"):
        InferenceConfig(known_axes=("w",))
    assert math.isclose(SpaceMousePerson().down_speed, 10e-3)


# ---------------------------------------------------------------------- writing and the CLI

def test_write_replaces_atomically(tmp_path, monkeypatch) -> None:
    from share_rl_envs.primitives.inference.build import InferenceResult

    path = tmp_path / "nets" / "net.yaml"
    InferenceResult(None, "old: 1\n", "", []).write(path)
    new = InferenceResult(None, "new: 2\n", "", [])

    def crash(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr("os.replace", crash)
    with pytest.raises(OSError, match="disk full"):
        new.write(path)
    assert path.read_text() == "old: 1\n" and [p.name for p in path.parent.iterdir()] == ["net.yaml"]
    monkeypatch.undo()
    assert new.write(path) == path and path.read_text() == "new: 2\n"
    assert [p.name for p in path.parent.iterdir()] == ["net.yaml"]


def _cli_error(capsys, *argv: str) -> str:
    from share_rl_envs.primitives.inference import cli

    with pytest.raises(SystemExit) as exit_:
        cli.main(list(argv))
    assert exit_.value.code == 2
    return capsys.readouterr().err


def test_cli_dataset_id_without_namespace_is_a_clear_error(tmp_path, capsys) -> None:
    out = str(tmp_path / "net.yaml")
    err = _cli_error(capsys, "--dataset", "demos-v0", "--root", str(tmp_path), "--out", out)
    assert "has no namespace" in err and "<namespace>/<name>-v<N>" in err and "--name" in err, err
    assert "Traceback" not in err
    # with a name for the net the id is looked up as it is (here: not there)
    err = _cli_error(capsys, "--dataset", "demos-v0", "--root", str(tmp_path), "--name", "mine", "--out", out)
    assert "no dataset 'demos-v0'" in err, err


def test_cli_refuses_recording_options_with_a_dataset(tmp_path, capsys) -> None:
    out = str(tmp_path / "net.yaml")
    dataset = ("--dataset", "sharerl/handd-6dof/demos-v0", "--root", str(tmp_path), "--out", out)
    err = _cli_error(capsys, *dataset, "--demos", "5")
    assert "--demos configures recording" in err and "drop --demos" in err, err
    err = _cli_error(capsys, *dataset, "--seed", "0", "--connector", "wide")
    assert "--connector, --seed" in err, err
    err = _cli_error(capsys, "--root", str(tmp_path), "--out", out)
    assert "drop --root" in err, err
    assert not (tmp_path / "net.yaml").exists()
