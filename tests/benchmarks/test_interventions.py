import json

from benchmarks import interventions


def _run(folder, curve, **extra):
    folder.mkdir(parents=True)
    (folder / "result.json").write_text(json.dumps({"env_id": "ShareRL/HanDD-AMP-v3", "curve": curve, **extra}))


def test_records_name_the_operator_version_of_their_run(tmp_path):
    window = {"env_steps": 2000, "intervention_rate": 0.4, "success_rate": 0.5, "cycle_time_s": 7.0}
    _run(tmp_path / "paper" / "SHaRe-RL" / "s0", [window], inputs={"operator": 2})
    _run(tmp_path / "paper" / "SHaRe-RL" / "s1", [window])  # from before the field
    records = interventions.records_for("SHaRe-RL", "paper", tmp_path)
    assert [(r["seed"], r["operator"]) for r in records] == [(0, 2), (1, "unversioned")]
    assert interventions.operator_of("SHaRe-RL_no-interventions", {"inputs": {"operator": 2}}) is None


def test_compare_draws_the_newest_curves_of_the_rows_and_names_a_missing_one(tmp_path):
    import pytest

    from share_rl.results import write_results
    from share_rl_algos.baselines import env_id
    from share_rl_envs.hil.operators import CORRECTIVE_OPERATOR_VERSION

    def rec(row, seed, steps, rate, env=None, operator=CORRECTIVE_OPERATOR_VERSION):
        return {"row": row, "profile": "paper", "seed": seed, "env_steps": steps, "intervention_rate": rate,
                "eval_success_rate": 1.0, "env_id": env or env_id("SHaRe-RL"), "operator": operator}

    records = [rec(row, seed, steps, rate) for row, rate in (("A", 0.3), ("B", 0.1)) for seed in (0, 1)
               for steps in (2000, 4000)] + [rec("A", 0, 2000, 0.9, env="ShareRL/HanDD-AMP-v1")]
    write_results("interventions", records, tmp_path)
    path = interventions.compare(["A", "B"], "paper", tmp_path)
    assert path.is_file() and path.name == "interventions_compare.png"
    with pytest.raises(ValueError, match="no stored interventions records for \\['C'\\]"):
        interventions.compare(["A", "C"], "paper", tmp_path)
