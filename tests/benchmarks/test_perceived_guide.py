"""The perceived-pose guide: the privileged guide inserts; a read-out that sees nothing leaves the plug where it is."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th

from benchmarks.perceived_guide import PerceivedPose, evaluate
from share_rl_algos.vision import load_encoder


class _Blind(th.nn.Module):
    """A read-out that reads (0 mm, 0 mm, 0 deg) from every frame: the plug looks aligned."""

    def forward(self, observations):
        return th.zeros(len(next(iter(observations.values()))), 3)


def test_the_privileged_guide_inserts_and_reads_no_error():
    r = evaluate("handd", "privileged", None, episodes=1, seed=0)
    assert r["success_rate"] == 1.0 and r["privileged"]
    assert all(v == 0.0 for v in r["readout_mae"].values())


def test_a_blind_read_out_fails_and_its_error_is_the_true_offset():
    r = evaluate("handd", "blind", PerceivedPose(load_encoder(), _Blind()), episodes=1, seed=0)
    assert r["success_rate"] == 0.0 and r["failures"]
    # perceived 0 - true offset: the bias is minus the plug's offset, which the guide never corrects
    assert r["readout_mae"]["x_mm"] == pytest.approx(abs(r["readout_bias"]["x_mm"])) and r["readout_mae"]["x_mm"] > 1.0
    assert np.isfinite(r["cycle_time_all_s"])
