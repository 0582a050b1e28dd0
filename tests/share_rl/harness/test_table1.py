"""The Table-1 pipeline: configs match the paper's table, and the whole run/collect path works on a tiny budget."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from share_rl.harness import table1, train
from share_rl.harness.evaluation import evaluate
from share_rl_algos.baselines import make_env
from share_rl_envs.hil.operators import CORRECTIVE_OPERATOR_VERSION
from share_rl_envs.registration import env_id
from share_rl.harness.configs import (DEFAULT_IMAGE_SHIFTS, PAPER_TABLE1, PROFILES, ROWS, VARIANT_TABLES,
                               Profile, changes_from_base, get_row, settings)

# The paper's Table 1 columns (Structure, Demos, Interventions) for the learned rows.
PAPER_COLUMNS = {
    "SAC_dense": (False, False, False), "HIL-SERL": (False, True, True), "SHaRe-BC": (True, True, True),
    "SHaRe-RL": (True, True, True), "SHaRe-RL_PPO": (True, False, False), "SHaRe-RL_no-demos": (True, False, False),
    "SHaRe-RL_no-interventions": (True, True, False), "SHaRe-RL_no-vision": (True, True, True),
}


def test_rows_are_the_papers_rows():
    assert list(ROWS) == list(PAPER_TABLE1)
    assert len(ROWS) == 10


@pytest.mark.parametrize("row", list(PAPER_COLUMNS))
def test_row_columns_match_the_paper(row):
    cfg = get_row(row)
    assert (cfg.structured, bool(cfg.demos), cfg.interventions) == PAPER_COLUMNS[row]
    assert cfg.vision == (row != "SHaRe-RL_no-vision")


def test_every_share_rl_learner_row_trains_with_the_capped_temperature():
    from share_rl.harness.configs import algorithm_settings

    learner_rows = [cfg for cfg in ROWS.values() if cfg.learner == "SHaRe-RL"]
    assert {cfg.row for cfg in learner_rows} == {"SHaRe-RL", "SHaRe-RL_no-demos", "SHaRe-RL_no-interventions",
                                                 "SHaRe-RL_no-vision"}
    for cfg in learner_rows:
        chosen = algorithm_settings(cfg)
        assert (chosen["ent_coef"], chosen["ent_coef_max"]) == ("auto_0.01", 0.2), cfg.row
        assert "gamma" not in chosen, cfg.row  # the share-rl preset's 0.99


def test_unknown_row_and_bad_profile_are_named():
    with pytest.raises(ValueError, match="unknown Table-1 row 'SHaRe'.*SHaRe-RL"):
        get_row("SHaRe")
    with pytest.raises(ValueError, match="total_steps must be >= 1"):
        Profile("bad", total_steps=0, eval_every=10)
    with pytest.raises(SystemExit):
        train.main(["NoSuchRow", "--profile", "tiny"])


def test_paper_budget_is_the_issues_budget():
    assert PROFILES["paper"].total_steps == 20_000
    assert PROFILES["paper"].final_eval_episodes == 20
    assert PROFILES["paper-budget"].total_steps == 3 * 3600 * 10  # the paper's 3 h of robot time at 10 Hz


def test_a_finished_run_resumes_without_retraining_and_refuses_to_overwrite(tmp_path):
    first = train.run("SHaRe-RL_no-vision", seed=0, profile="tiny", root=tmp_path, threads=1)
    assert first["env_steps"] == PROFILES["tiny"].total_steps
    assert [h["env_steps"] for h in first["curve"]] == [60, 120]
    with pytest.raises(FileExistsError, match="--resume"):
        train.run("SHaRe-RL_no-vision", seed=0, profile="tiny", root=tmp_path, threads=1)
    again = train.run("SHaRe-RL_no-vision", seed=0, profile="tiny", root=tmp_path, threads=1, resume=True)
    assert again["env_steps"] == first["env_steps"]
    assert again["curve"] == first["curve"]  # history restored from the checkpoint, no step trained twice
    assert again["train_git_revs"] == first["train_git_revs"] == [train.git_rev()]  # same checkout: one entry
    assert again["wall_time_s"] >= first["wall_time_s"] - 1e-6
    redone = train.reevaluate("SHaRe-RL_no-vision", seed=0, profile="tiny", root=tmp_path)
    assert redone["episode_success"] == first["episode_success"]  # deterministic policy, same eval seeds
    assert redone["curve"] == first["curve"] and redone["wall_time_s"] == again["wall_time_s"]


def test_variants_stay_out_of_the_table_and_change_one_setting_of_their_base():
    tables = VARIANT_TABLES
    names = [n for table in tables for n in table]
    assert len(set(names)) == len(names) and not set(names) & set(ROWS)
    assert all(cfg.base is None for cfg in ROWS.values())
    for name in names:
        assert len(changes_from_base(get_row(name))) == 1, (name, changes_from_base(get_row(name)))
    assert changes_from_base(get_row("SHaRe-RL_auto-temperature")) == {"ent_coef_max": None}
    assert changes_from_base(get_row("SHaRe-RL_fixed-temperature_gamma-0.97")) == {"gamma": 0.97}
    assert changes_from_base(get_row("SHaRe-RL_no-interventions_fixed-temperature")) == {"ent_coef": 0.01}
    assert changes_from_base(get_row("SHaRe-RL_no-shift-aug")) == {"image_shifts": 0}
    assert changes_from_base(get_row("SHaRe-RL_wide-std")) == {"policy_kwargs": {"log_std_max": 2.0}}
    assert changes_from_base(get_row("SHaRe-RL_std-1")) == {"policy_kwargs": {"log_std_max": 0.0}}
    assert changes_from_base(get_row("SHaRe-RL_mse-bc")) == {"bc_loss": "mse"}
    # the experiment behind the row's bound trained what the row is now
    assert settings(get_row("SHaRe-RL_std-1")) == settings(get_row("SHaRe-RL"))
    assert changes_from_base(get_row("SHaRe-RL")) == {}
    with pytest.raises(ValueError, match="shadow"):
        settings(dataclasses.replace(get_row("SHaRe-RL"), algo_kwargs={"demos": 3}))
    # the SHaRe-RL learner's defaults are stated once (share_rl_algos.baselines); rows state only changes
    assert get_row("SHaRe-RL").algo_kwargs == {}
    assert settings(get_row("SHaRe-RL"))["bc_q_filter"] is True
    assert settings(get_row("SHaRe-RL_plain-bc"))["bc_q_filter"] is False
    assert changes_from_base(get_row("SHaRe-RL_plain-bc")) == {"bc_q_filter": False}
    with pytest.raises(ValueError, match="wall_budget_s"):
        Profile("bad", total_steps=10, eval_every=10, wall_budget_s=0)


def test_a_wall_budget_stops_training_and_a_spent_budget_stays_spent(tmp_path):
    profile = dataclasses.replace(PROFILES["tiny"], total_steps=100_000, eval_every=100_000, wall_budget_s=3.0)
    cfg = get_row("SHaRe-RL_no-vision")
    first = train.train(cfg, 0, profile, tmp_path, resume=False, progress_bar=False)
    assert 0 < first["env_steps"] < profile.total_steps
    assert first["wall_time_s"] >= 3.0 and first["gradient_steps"] > 0
    again = train.train(cfg, 0, profile, tmp_path, resume=True, progress_bar=False)
    assert again["env_steps"] == first["env_steps"]


def test_every_row_shifts_its_images_and_the_demos_carry_shifted_features(tmp_path):
    on_policy = {"SHaRe-RL_PPO"}  # see configs.py: the shifts would bias PPO's importance ratio
    assert {cfg.image_shifts for name, cfg in ROWS.items() if name not in on_policy} == {DEFAULT_IMAGE_SHIFTS}
    assert DEFAULT_IMAGE_SHIFTS > 0
    assert all(ROWS[name].image_shifts == 0 for name in on_policy)
    result = train.run("SHaRe-RL", seed=0, profile="tiny", root=tmp_path, threads=1)
    assert result["env_steps"] == PROFILES["tiny"].total_steps and result["config"]["image_shifts"] == DEFAULT_IMAGE_SHIFTS


def test_failed_rollouts_count_as_timeouts():
    """Paper: cycle time runs until success or the timeout; a rollout that fails early must not look fast."""
    env = make_env("SHaRe-RL", vision=False, training=False)
    away = lambda obs: np.array([1.0, 1.0, 0.0], dtype=np.float32)  # noqa: E731  (drives out of the workspace)
    result = evaluate(away, env, episodes=2, seed=0, record_trace=True)
    assert result["success_rate"] == 0.0
    u = env.unwrapped
    assert len(result["trace"]) < u.max_episode_steps  # it did end early
    assert all(c >= u.max_episode_steps * u.sim.config.ctrl_dt for c in result["episode_cycle_time_s"])


def test_tiny_table1_end_to_end(tmp_path):
    """Every row trains/evaluates and the collector writes the table, the generalization file and figures."""
    out = tmp_path / "results"
    table1.main(["--profile", "tiny", "--seeds", "0", "--jobs", "1", "--run-root", str(tmp_path / "runs"),
                 "--results-dir", str(out)])
    records = json.loads((out / "table1.json").read_text())["records"]
    assert sorted(r["row"] for r in records) == sorted(ROWS)
    for r in records:
        assert r["profile"] == "tiny" and r["seed"] == 0
        structured = not ROWS[r["row"]].trains or ROWS[r["row"]].structured
        assert r["env_id"] == env_id("handd", "AMP" if structured else "6DoF")
        assert 0.0 <= r["success_rate"] <= 1.0
        assert r["cycle_time_s"] > 0 and r["wall_time_s"] >= 0
        assert r["env_steps"] >= (PROFILES["tiny"].total_steps if ROWS[r["row"]].trains else 0)
        assert r["train_git_revs"] == [train.git_rev()]
    md = (out / "table1.md").read_text()
    assert all(f"| {row} |" in md for row in ROWS)
    assert "Trained from commits: `" in md and "not recorded" not in md
    gen = json.loads((out / "generalization.json").read_text())["records"]
    assert {g["connector"] for g in gen} == {"handd", "wide", "twin_key"}
    for name in ("table1_curves_tiny", "occupancy_tiny", "forces_tiny", "generalization_tiny"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    # collecting again without training reproduces the same records
    table1.main(["--profile", "tiny", "--collect", "--run-root", str(tmp_path / "runs"), "--results-dir", str(out),
                 "--no-figures"])
    assert json.loads((out / "table1.json").read_text())["records"] == records


def test_each_section_names_its_env_version_and_flags_a_mix(tmp_path):
    """Results of the v0 envs (before env_id was recorded) must not pass for v1 results."""
    run = {"seed": 0, "success_rate": 1.0, "cycle_time_s": 9.0, "cycle_time_success_s": 9.0, "env_steps": 0,
           "wall_time_s": 1.0}
    old = [{**run, "row": "Human", "profile": "quick"}]  # written before records carried env_id
    table1.write_table("quick", old, tmp_path)
    new = [{**run, "row": row, "profile": "tiny", "env_id": "ShareRL/HanDD-AMP-v1"} for row in ("Human", "Random")]
    table1.write_table("tiny", new, tmp_path)
    sections = (tmp_path / "table1.md").read_text().split("## Profile ")
    quick, tiny = (next(s for s in sections if s.startswith(f"`{p}`")) for p in ("quick", "tiny"))
    assert "Envs: v0 (v0's success check also accepted a plug pushed down beside the housing" in quick
    assert "Envs: v1." in tiny and "Mixed" not in tiny
    table1.write_table("tiny", [new[0], {**run, "row": "Random", "profile": "tiny"}], tmp_path)
    assert "Envs: v0, v1 (v0's" in (tmp_path / "table1.md").read_text() and "Mixed env versions" in (
        tmp_path / "table1.md").read_text()


def test_collecting_one_row_keeps_the_other_rows_records(tmp_path):
    run = {"seed": 0, "profile": "paper", "success_rate": 1.0, "cycle_time_s": 9.0, "cycle_time_success_s": 9.0,
           "env_steps": 0, "wall_time_s": 1.0, "env_id": "ShareRL/HanDD-AMP-v1"}
    table1.write_table("paper", [{**run, "row": "Human"}, {**run, "row": "Random"}], tmp_path)
    table1.write_table("paper", [{**run, "row": "Human", "success_rate": 0.5, "env_id": "ShareRL/HanDD-AMP-v3"}],
                       tmp_path)
    records = {r["row"]: r for r in json.loads((tmp_path / "table1.json").read_text())["records"]}
    assert set(records) == {"Human", "Random"} and records["Human"]["success_rate"] == 0.5
    assert records["Human"]["intervention_curve"] == []
    curve = [{"env_steps": 60, "intervention_rate": 0.5}, {"env_steps": 120, "intervention_rate": 0.25}]
    assert table1.table1_record({**run, "row": "SHaRe-RL", "curve": curve})["intervention_curve"] == \
        [[60, 0.5], [120, 0.25]]
    assert "Mixed env versions" in (tmp_path / "table1.md").read_text()


def test_checkouts_line_names_each_commit_s_rows_and_the_unrecorded_ones():
    records = [{"row": "SHaRe-RL", "train_git_revs": ["a" * 40, "b" * 40 + "+dirty"]},
               {"row": "Human", "train_git_revs": ["a" * 40]}, {"row": "SHaRe-RL_PPO"}]
    assert table1.checkouts_line(records) == (
        "Trained from commits: `aaaaaaa` SHaRe-RL, Human; `bbbbbbb+dirty` SHaRe-RL; `not recorded` SHaRe-RL_PPO.")
    assert "not recorded (these runs predate" in table1.checkouts_line(records[2:])


def test_a_profile_with_a_success_target_stops_at_the_first_evaluation_that_reaches_it(tmp_path, monkeypatch):
    import share_rl.harness.callbacks as callbacks

    real = callbacks.evaluate

    def succeed(*args, **kwargs):
        return {**real(*args, **kwargs), "success_rate": 1.0}

    monkeypatch.setattr(callbacks, "evaluate", succeed)
    monkeypatch.setitem(PROFILES, "tiny-stop", dataclasses.replace(PROFILES["tiny"], name="tiny-stop",
                                                                   stop_at_success=0.95))
    result = train.run("SHaRe-RL_no-vision", seed=0, profile="tiny-stop", root=tmp_path, threads=1)
    assert [h["env_steps"] for h in result["curve"]] == [60]  # stopped at the first evaluation, not at 120
    assert result["steps_to_95"] == 60
    with pytest.raises(ValueError, match="stop_at_success"):
        Profile("bad", total_steps=10, eval_every=5, stop_at_success=1.5)


def test_a_run_is_not_resumed_on_other_inputs_and_is_reevaluated_on_its_own(tmp_path):
    first = train.run("SHaRe-RL_no-vision", seed=0, profile="tiny", root=tmp_path, threads=1)
    folder = train.run_dir("SHaRe-RL_no-vision", 0, "tiny", tmp_path)
    state = json.loads((folder / "state.json").read_text())
    asked = {"bc_coef": 1.0, "bc_q_filter": True, "ent_coef": "auto_0.01", "ent_coef_max": 0.2,
             "policy_kwargs": {"log_std_max": 0.0}}
    # no vision: no encoder, no shifts; interventions: the operator's version
    assert state["inputs"] == {"env_id": first["env_id"], "algorithm": asked, "operator": CORRECTIVE_OPERATOR_VERSION}
    trained = first["algorithm"]  # what the model trained with, the preset resolved
    assert (trained["ent_coef"], trained["ent_coef_max"], trained["gamma"], trained["gradient_steps"]) == \
        ("auto_0.01", 0.2, 0.99, 3)
    (folder / "state.json").write_text(json.dumps({**state, "inputs": {"env_id": "ShareRL/HanDD-AMP-NoVision-v1"}}))
    with pytest.raises(ValueError, match=r"cannot be resumed.*env_id: trained with 'ShareRL/HanDD-AMP-NoVision-v1'.*--restart"):
        train.run("SHaRe-RL_no-vision", seed=0, profile="tiny", root=tmp_path, threads=1, resume=True)
    fixed = {**state["inputs"], "algorithm": {**asked, "ent_coef": 0.01, "ent_coef_max": None}}
    (folder / "state.json").write_text(json.dumps({**state, "inputs": fixed}))
    with pytest.raises(ValueError, match=r"cannot be resumed.*algorithm: trained with .*'ent_coef': 0.01"):
        train.run("SHaRe-RL_no-vision", seed=0, profile="tiny", root=tmp_path, threads=1, resume=True)
    # a checkpoint from before the algorithm settings were recorded is resumed on what it does record ...
    now = train.run_inputs(get_row("SHaRe-RL_no-vision"))
    (folder / "state.json").write_text(json.dumps(
        {**state, "inputs": {"env_id": first["env_id"], "operator": CORRECTIVE_OPERATOR_VERSION}}))
    train._check_resumable(get_row("SHaRe-RL_no-vision"), folder, now, "")
    # a checkpoint from before the spread bound trained with SB3's: resumed as the variant that names it, not
    # as the bounded row
    old = {k: v for k, v in asked.items() if k != "policy_kwargs"}
    (folder / "state.json").write_text(json.dumps({**state, "inputs": {**state["inputs"], "algorithm": old}}))
    wide = dataclasses.replace(get_row("SHaRe-RL_no-vision"), algo_kwargs={"policy_kwargs": {"log_std_max": 2.0}})
    train._check_resumable(wide, folder, train.run_inputs(wide), "")
    with pytest.raises(ValueError, match=r"algorithm: trained with .*now .*'log_std_max': 0.0"):
        train._check_resumable(get_row("SHaRe-RL_no-vision"), folder, now, "")
    # ... but one from before the operator was versioned is not resumed under a versioned one
    (folder / "state.json").write_text(json.dumps({**state, "inputs": {"env_id": first["env_id"]}}))
    with pytest.raises(ValueError, match=rf"operator: trained with 'unversioned', now {CORRECTIVE_OPERATOR_VERSION}"):
        train._check_resumable(get_row("SHaRe-RL_no-vision"), folder, now, "")
    assert train.record_operator_version(first) == CORRECTIVE_OPERATOR_VERSION
    assert train.record_operator_version({"config": {"interventions": True}}) == "unversioned"  # predates the field
    assert train.record_operator_version({"config": {"interventions": False}}) is None
    # a finished run of an older env version is evaluated on that version
    record = json.loads((folder / "result.json").read_text())
    old = {**record, "env_id": "ShareRL/HanDD-AMP-v2", "config": {**record["config"], "image_shifts": 0}}
    cfg, encoder, version = train.run_settings(get_row("SHaRe-RL"), old)
    assert version == 2 and cfg.image_shifts == 0 and (encoder.norm, encoder.stem_kind) == ("group", "7x7")
    assert train.run_settings(get_row("SHaRe-RL"), {})[2] == 0  # records without env_id predate v1


def test_an_arms_collect_replaces_only_the_runs_it_collected(tmp_path):
    import argparse

    from share_rl.results import stored_records, write_results

    old = [{"variant": "SHaRe-RL", "seed": 0, "profile": "paper", "success_rate": 1.0},
           {"variant": "SHaRe-RL_fixed-temperature", "seed": 0, "profile": "paper", "success_rate": 0.5},
           {"variant": "SHaRe-RL_fixed-temperature", "seed": 0, "profile": "quick", "success_rate": 0.1}]
    write_results("arms", old, tmp_path)
    args = argparse.Namespace(profile="paper", run_root=tmp_path / "runs", results_dir=tmp_path)
    new = [{"variant": "SHaRe-RL_fixed-temperature", "seed": 0, "profile": "paper", "success_rate": 0.9}]
    table1.merge_arm_records("arms", argparse.ArgumentParser(), args, new)
    kept = {(r["variant"], r["profile"]): r["success_rate"] for r in stored_records(tmp_path / "arms.json")}
    assert kept == {("SHaRe-RL", "paper"): 1.0, ("SHaRe-RL_fixed-temperature", "paper"): 0.9,
                    ("SHaRe-RL_fixed-temperature", "quick"): 0.1}
    with pytest.raises(SystemExit):  # nothing collected: an error, the file untouched
        table1.merge_arm_records("arms", argparse.ArgumentParser(), args, [])
    assert len(stored_records(tmp_path / "arms.json")) == 3


def test_a_section_names_the_operator_versions_and_flags_a_mix(tmp_path):
    run = {"seed": 0, "profile": "tiny", "success_rate": 1.0, "cycle_time_s": 9.0, "cycle_time_success_s": 9.0,
           "env_steps": 0, "wall_time_s": 1.0, "env_id": "ShareRL/HanDD-AMP-v3"}
    corrected = lambda row, version: {**run, "row": row, "config": {"interventions": True},  # noqa: E731
                                      "inputs": {"operator": version}}
    table1.write_table("tiny", [corrected("SHaRe-RL_no-vision", 2), {**run, "row": "Human"}], tmp_path)
    text = (tmp_path / "table1.md").read_text()
    assert "Corrective operator versions: v2 (" in text and "Mixed: the rows" not in text
    records = json.loads((tmp_path / "table1.json").read_text())["records"]
    assert {r["row"]: r["operator"] for r in records} == {"SHaRe-RL_no-vision": 2, "Human": None}
    table1.write_table("tiny", [{**run, "row": "SHaRe-BC", "config": {"interventions": True}}], tmp_path)  # unversioned
    assert "Corrective operator versions: unversioned (v1 or older), v2 (" in (tmp_path / "table1.md").read_text()
    assert "Mixed: the rows with interventions" in (tmp_path / "table1.md").read_text()
    assert table1.operator_version({"row": "SHaRe-RL"}) == "unversioned"  # a record from before the field
    assert table1.operator_version({"row": "SHaRe-RL_no-interventions"}) is None
    assert table1.operator_version({"row": "Human"}) is None


def test_runs_are_collected_under_the_row_their_folder_names(tmp_path):
    for row in ("SHaRe-RL", "SHaRe-RL_wide-std"):
        folder = tmp_path / "paper" / row / "s0"
        folder.mkdir(parents=True)
        (folder / "result.json").write_text(json.dumps({"row": "SHaRe-RL", "seed": 0, "success_rate": 1.0}))
    assert sorted(r["row"] for r in table1.load_results("paper", tmp_path)) == ["SHaRe-RL", "SHaRe-RL_wide-std"]
