"""Figures drawn from runs' results (synthetic runs here)."""

from __future__ import annotations

from share_rl.harness.figures import budget_curves, make_figures


def _run(row: str, profile: str, seed: int, steps: list[int]) -> dict:
    return {"row": row, "profile": profile, "seed": seed,
            "curve": [{"env_steps": s, "success_rate": s / steps[-1], "intervention_rate": 1 - s / steps[-1],
                       "cycle_time_s": 9.0, "wall_time_s": s / 10} for s in steps]}


def test_budget_curves_draw_a_longer_profile_beside_the_reference_profiles_runs(tmp_path):
    budget = [_run("HIL-SERL", "paper-budget", s, [6000, 12000, 18000]) for s in (0, 1)]
    paper = [_run(row, "paper", s, [2000, 4000]) for row in ("HIL-SERL", "SHaRe-RL") for s in (0, 1)]
    path = budget_curves("paper-budget", budget, paper, out=tmp_path)
    assert path.name == "table1_curves_paper-budget_vs_paper.png" and path.stat().st_size > 10_000
    assert budget_curves("paper-budget", [], paper, out=tmp_path) is None  # nothing finished yet
    made = make_figures("paper-budget", budget, tmp_path, reference=paper)
    assert path in made


def test_the_reference_profile_always_shows_share_rl_once():
    from share_rl.harness.figures import reference_rows

    assert reference_rows(["HIL-SERL"]) == ["HIL-SERL", "SHaRe-RL"]
    assert reference_rows(["HIL-SERL", "SHaRe-RL"]) == ["HIL-SERL", "SHaRe-RL"]
