import numpy as np
import pytest

from benchmarks import intervention_triggers
from share_rl_algos.baselines import make_env


class DoNothing:
    """A policy that commands no motion on its axes: it fails, so the operator corrects it."""

    def __init__(self, env):
        self.shape = env.action_space.shape

    def predict(self, obs, deterministic=False):
        return np.zeros(self.shape, dtype=np.float32), None


def test_counts_add_up_and_a_failing_policy_is_corrected():
    env = make_env("SHaRe-RL", vision=False, training=True, seed=0)
    stats = intervention_triggers.run_mode(DoNothing(env), env, "deterministic", episodes=2, seed=0)
    driven = round(stats["intervention_rate"] * stats["steps"])
    assert driven > 0 and stats["corrections_per_episode"] >= 1
    # every operator-driven step belongs to one correction
    assert sum(stats["trigger_steps"].values()) == driven
    # a plug left on the housing is taken over before it is in the slot (then MP-Net pushes it in)
    assert stats["phases"]["approach"] >= 2 and stats["triggers"]["jam"] >= 2
    assert stats["policy_spread"] is None  # not a SAC-family actor


def test_phase_boundary():
    assert intervention_triggers.phase_of(0.0) == "approach"
    assert intervention_triggers.phase_of(intervention_triggers.IN_SLOT_DEPTH - 1e-6) == "approach"
    assert intervention_triggers.phase_of(intervention_triggers.IN_SLOT_DEPTH) == "in_slot"


def test_a_row_without_interventions_is_named():
    env = make_env("SHaRe-RL", vision=False, training=True, seed=0, interventions=False)
    with pytest.raises(TypeError, match="InterventionWrapper"):
        intervention_triggers.run_mode(DoNothing(env), env, "deterministic", episodes=1, seed=0)


def test_spread_stats_against_the_gaussian():
    means = np.array([[3.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    stds = np.array([[3.0, 0.1], [2.0, 0.1], [0.5, 0.1]])
    spread = intervention_triggers.spread_stats(means, stds, ("x", "c"))
    assert spread["x"]["wide_share"] == pytest.approx(2 / 3)
    assert spread["x"]["median_abs_mean_when_wide"] == pytest.approx(1.5)
    # P(N(3, 3) < 0) = Phi(-1) = 0.1587; P(N(0, 2) < 0) = 0.5
    assert spread["x"]["wrong_sign_probability_when_wide"] == pytest.approx((0.158655 + 0.5) / 2, abs=1e-5)
    assert spread["c"] == {"wide_share": 0.0, "median_abs_mean_when_wide": None, "wrong_sign_probability_when_wide": None}


def test_rows_without_the_operator_and_unknown_rows_are_refused(capsys):
    with pytest.raises(SystemExit):
        intervention_triggers.main(["--rows", "SHaRe-RL_no-interventions"])
    assert "without the corrective operator" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        intervention_triggers.main(["--rows", "SHaRe-RL_typo"])
    assert "unknown Table-1 row" in capsys.readouterr().err


def test_a_run_measured_again_replaces_only_its_own_records(tmp_path):
    from share_rl.results import stored_records

    def rec(row, seed, rate):
        return {"row": row, "seed": seed, "profile": "paper", "env_id": "ShareRL/HanDD-AMP-v3",
                "trained_with_operator": 2, "intervention_rate": rate}

    intervention_triggers.store([rec("SHaRe-RL", 0, 0.3), rec("SHaRe-RL", 1, 0.3)], tmp_path)
    intervention_triggers.store([rec("SHaRe-RL_mse-bc", 0, 0.1), rec("SHaRe-RL", 1, 0.2)], tmp_path)
    stored = {(r["row"], r["seed"]): r["intervention_rate"] for r in stored_records(tmp_path / "intervention_triggers.json")}
    assert stored == {("SHaRe-RL", 0): 0.3, ("SHaRe-RL", 1): 0.2, ("SHaRe-RL_mse-bc", 0): 0.1}
