"""docs/results.md and the README's headline table are what ``python -m benchmarks.results_doc`` writes."""

from __future__ import annotations

import json
import shutil

import pytest

from benchmarks import results_doc

FIX = "run `python -m benchmarks.results_doc` and commit docs/results.md and README.md"


def test_committed_results_doc_is_current():
    assert results_doc.DOC_PATH.is_file(), f"docs/results.md is missing; {FIX}"
    assert results_doc.DOC_PATH.read_text() == results_doc.render_results(), \
        f"docs/results.md differs from benchmarks/results/*.json; {FIX}"


def test_readme_headline_table_is_current():
    readme = results_doc.README_PATH.read_text()
    assert readme == results_doc.render_readme(readme), f"README.md's Table-1 block differs from table1.json; {FIX}"


def test_every_result_file_is_in_the_doc():
    text = results_doc.render_results()
    for path in sorted(results_doc.RESULTS_DIR.glob("*.json")):
        assert f"({results_doc.LINK}{path.name})" in text, f"{path.name} has no section in docs/results.md"


def test_output_follows_the_data(tmp_path):
    """A changed number in a result file changes the generated doc and README block (no typed numbers)."""
    results = tmp_path / "results"
    shutil.copytree(results_doc.RESULTS_DIR, results)
    before_doc, before_block = results_doc.render_results(results), results_doc.readme_block(results)
    table1 = json.loads((results / "table1.json").read_text())
    for record in table1["records"]:
        if record["row"] == "SHaRe-RL" and record["profile"] == "paper":
            record["success_rate"] = 0.123
    (results / "table1.json").write_text(json.dumps(table1))
    after_doc, after_block = results_doc.render_results(results), results_doc.readme_block(results)
    assert after_doc != before_doc and after_block != before_block
    assert "12 [12, 12] (12, 12)" in after_doc
    assert results_doc.render_results(results) == after_doc  # deterministic


def test_readme_without_markers_is_an_error():
    with pytest.raises(ValueError, match="table1:start"):
        results_doc.render_readme("# a README without the markers\n")


def test_mean_with_bootstrap_interval():
    assert results_doc.pm([0.95, 1.0], 100, 0) == "98 [95, 100] (95, 100)"
    assert results_doc.pm([0.95, 1.0], 100, 0, per_seed=False) == "98 [95, 100]"
    assert results_doc.pm([3.0]) == "3.0 [3.0, 3.0]"
    assert results_doc.pm([None, None]) == "-"


def test_faults_table_lists_every_case_with_its_message(tmp_path):
    """Each fault case is a row; placeholders such as ``<run>`` survive as text, not as HTML tags."""
    text = results_doc.render_results()
    faults = json.loads((results_doc.RESULTS_DIR / "faults.json").read_text())
    section = text[text.index("## Faults"):]
    for record in faults["records"]:
        assert f"| {results_doc.md_text(record['case'])} | {record['trials']} | {record['recovered']} |" in section
    assert "<run>" not in section and "&lt;run&gt;" in section
    assert results_doc.md_text("a | b <c>") == "a \\| b &lt;c&gt;"


def _write(folder, name: str, records: list[dict], **extra) -> None:
    (folder / f"{name}.json").write_text(json.dumps({"git_rev": "abc", **extra, "records": records}))


def test_force_safety_and_interventions_sections_follow_their_files(tmp_path):
    """Without the files the doc says how to make them; with them each has a section built from the data."""
    results = tmp_path / "results"
    shutil.copytree(results_doc.RESULTS_DIR, results)
    for name in ("force_safety", "interventions"):
        (results / f"{name}.json").unlink(missing_ok=True)
    text = results_doc.render_results(results)
    assert "`force_safety.json` is not committed yet" in text and "`interventions.json` is not committed yet" in text
    axes = dict(zip("xyzabc", (1.5, 2.5, 27.25, 0.125, 0.25, 0.375)))
    excess = dict(zip("xyzabc", (-4.0, -4.0, 0.5, -0.4, -0.4, float("-inf"))))
    _write(results, "force_safety", [{"env_id": "ShareRL/HanDD-AMP-v2", "policy": "random", "steps": 10000,
                                      "peak_N": axes, "sustained_excess_N": excess, "target_applies": True,
                                      "meets_target": True, "sim_unstable": 0}], sustained_window_s=0.1)
    _write(results, "interventions", [
        {"row": "SHaRe-RL", "profile": "paper", "seed": 0, "env_id": "ShareRL/HanDD-AMP-v2", "finished": True,
         "env_steps": steps, "intervention_rate": rate, "eval_success_rate": success, "ent_coef": 0.05, "falls": True}
        for steps, rate, success in ((2000, 0.61, 0.2), (20000, 0.07, 1.0))]
        + [{"row": "SHaRe-RL", "profile": "paper", "seed": 0, "env_id": "ShareRL/HanDD-AMP-v2", "finished": True,
            "env_steps": 20000, "intervention_rate": 0.3, "eval_success_rate": 0.5, "ent_coef": 0.2, "falls": False,
            "operator": 2}])
    text = results_doc.render_results(results)
    force = text[text.index("## Force safety"):text.index("## Interventions over training")]
    assert "| ShareRL/HanDD-AMP-v2 | `random` | rigid | 10000 | 1.5 / 2.5 / 27.2 | 0.12 / 0.25 / 0.38 |" in force
    assert "| -4.00 / -4.00 / 0.50 | -0.400 / -0.400 / - | ✓ | ✓ | 0 |" in force
    assert f"({results_doc.LINK}force_safety.json)" in force
    interventions = text[text.index("## Interventions over training"):]
    # a record from before the operator field, and one of the same seed and env under operator v2: two runs
    assert ("| SHaRe-RL | paper | 0 | ShareRL/HanDD-AMP-v2 | unversioned (v1 or older) | ✓ | 2 | 2k – 20k | 0.61 | "
            "0.07 | ✓ | 20 | 100 | 0.050 |") in interventions
    assert "| SHaRe-RL | paper | 0 | ShareRL/HanDD-AMP-v2 | v2 | ✓ | 1 | 20k – 20k | 0.30 | 0.30 | ✗ | 50 | 50 |" in (
        interventions)
    assert f"({results_doc.LINK}interventions.json)" in interventions


def test_operators_section_marks_the_privileged_row_and_old_cycle_times(tmp_path):
    results = tmp_path / "results"
    shutil.copytree(results_doc.RESULTS_DIR, results)
    row = {"name": "oracle", "env_id": "ShareRL/HanDD-AMP-v1", "limiter": "adaptive", "episodes": 2,
           "privileged": True, "note": "privileged, never a learned row", "success_rate": 1.0, "cycle_time_s": 3.25,
           "cycle_time_all_s": 3.25, "full_cycle_time_s": 6.9, "failures": {}, "paper_success_rate": None,
           "paper_cycle_time_s": None}
    _write(results, "operators", [row])
    section = results_doc.render_results(results)
    section = section[section.index("## Operators"):section.index("## Collision test")]
    assert "| `oracle` (privileged) | ShareRL/HanDD-AMP-v1 | `adaptive` | 2 | 100 | 3.25 | 3.25 | 6.90 | - | - | - |" in section
    assert "before v2 `cycle_time` ran to the episode end" in section
    assert "`oracle`: privileged, never a learned row." in section


def test_encoder_probe_section_says_what_each_readout_was_fitted_on(tmp_path):
    """HanDD read-outs first, then the procedural ones with their connector count; the intro's frame count is a
    HanDD read-out's even when a procedural record comes first in the file."""
    scores = {"x_mae_mm": 0.1, "y_mae_mm": 0.2, "c_mae_deg": 0.3, "x_bias_mm": 0.01, "y_bias_mm": -0.02,
              "c_bias_deg": 0.03, "c_within_tolerance": 0.9}
    pretrain = {"objective": "supervised", "data": "procedural", "held_out": ["wide", "twin_key"]}
    _write(tmp_path, "encoder_probe", [
        {"weights": "enc.pt", "pretrain": pretrain, "view": "local", "train_connector": "procedural",
         "train_connectors": 75, "train_images": 2000, "test_connector": "wide", "git_rev": "abcdef0123", **scores},
        {"weights": "enc.pt", "pretrain": pretrain, "view": "local", "train_images": 3000, "test_connector": "wide",
         **scores}])
    text = "\n".join(results_doc.section_encoder_probe(tmp_path))
    assert "fitted on 3000 HanDD frames" in text
    handd = text.index("| `enc.pt` | supervised | procedural | wide, twin_key | local | HanDD | wide |")
    procedural = text.index("| local | 75 procedural connectors | wide |")
    assert handd < procedural and "| `abcdef0` |" in text[procedural:]
