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
