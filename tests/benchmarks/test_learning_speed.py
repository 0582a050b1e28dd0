"""The learning-speed benchmark's record handling: a seed's previous measurement becomes its ``before``."""

from __future__ import annotations

from benchmarks import learning_speed


def _record(seed: int, steps_to_95: int | None, **extra) -> dict:
    curve = [{"env_steps": s, "success_rate": r, "wall_time_s": s / 10, "intervention_rate": 0.3}
             for s, r in ((500, 0.0), (1000, 0.6), (1500, 1.0))]
    return {"row": "SHaRe-RL", "profile": "speed", "seed": seed, "env_id": "ShareRL/HanDD-AMP-v3",
            "env_steps_to_95": steps_to_95, "wall_s_to_95": None if steps_to_95 is None else 150.0,
            "train_git_revs": ["abc"], "curve": curve, **extra}


def test_previous_measurement_keeps_the_curve_and_drops_its_own_before():
    old = _record(0, 1500, before={"curve": [{"env_steps": 1, "success_rate": 0.0}]},
                  algorithm={"ent_coef": "auto_0.01", "gamma": 0.99})
    before = learning_speed.previous_measurement(old)
    assert before["steps_to_95"] == 1500 and before["wall_s_to_95"] == 150.0
    assert before["algorithm"] == {"ent_coef": "auto_0.01", "gamma": 0.99} and "before" not in before
    assert before["curve"] == [{"env_steps": s, "success_rate": r} for s, r in ((500, 0.0), (1000, 0.6), (1500, 1.0))]
    assert learning_speed.previous_measurement(_record(1, None))["algorithm"] is None  # records before the field


def test_plot_draws_the_new_curve_beside_the_previous_one(tmp_path):
    new = _record(0, 1000, before=learning_speed.previous_measurement(_record(0, 1500)))
    path = learning_speed.plot([new, _record(1, None)], {}, tmp_path / "speed.png")
    assert path.stat().st_size > 10_000


def test_the_machine_probe_times_a_gradient_step_of_the_row_s_learner_and_restores_the_threads():
    import torch as th

    from benchmarks.learner_throughput import row_learner_probe_ms

    threads = th.get_num_threads()
    ms = row_learner_probe_ms(threads=1, steps=3, batch=16)
    assert 0.0 < ms < 60_000.0 and th.get_num_threads() == threads
