import numpy as np
import pytest

from benchmarks import demo_actions


def test_axis_stats_against_counted_truth():
    actions = np.array([[0.0, 1.0], [-1.0, 0.5], [0.0, 0.0], [0.25, -0.9995]])
    x, c = demo_actions.axis_stats(actions, ("x", "c"))
    assert (x["axis"], x["transitions"], x["zero_share"], x["full_share"]) == ("x", 4, 0.5, 0.25)
    assert x["mean_abs"] == pytest.approx(1.25 / 4) and x["median_abs_when_moving"] == pytest.approx(0.625)
    assert (c["zero_share"], c["full_share"]) == (0.25, 0.5)
    with pytest.raises(ValueError, match="do not match the axes"):
        demo_actions.axis_stats(actions, ("x", "y", "c"))


def test_missing_demos_name_the_command_that_makes_them(tmp_path, capsys):
    with pytest.raises(SystemExit):
        demo_actions.main(["--runs", str(tmp_path), "--results-dir", str(tmp_path)])
    assert "share_rl_envs.hil.generate" in capsys.readouterr().err
