"""``ShareRL/HanDD-6DoF-v3``: the unstructured counterpart (full 6-DoF task-space actions, no primitives)."""

from __future__ import annotations

import numpy as np

from share_rl_envs.core.controller import AxisMode, HybridCommand
from share_rl_envs.primitives import ActionSpec
from share_rl_envs.tasks.insertion_env import InsertionEnv

V = AxisMode.VELOCITY


class HanDD6DoFEnv(InsertionEnv):
    """
    ## Description
    The same cell, reset noise, observations, rewards and success definition as
    `ShareRL/HanDD-AMP-v3`, but without manipulation primitives: from the reset pose the
    agent commands all six task-frame velocities every step, for 90 steps (9 s). It has to
    find the slot, descend and push the plug past the latch itself (under the same force
    limits: the adaptive 5 N contact limit lets the ~4 N HanDD latch pass).

    ## Action space
    `Box(-1, 1, (6,), float32)`: `(vx, vy, vz, wa, wb, wc)` scaled to +-20 mm/s and
    +-0.75 rad/s. Clipping and errors as in the AMP env.

    ## Observation space
    As `HanDD-AMP-v3` (the wrist image is the same local view); with every axis learned, `state` holds only the twist (2 x 6) unless
    `pose_in_state="all"`.

    ## Episode end
    Latched: `terminated` (success); left the workspace: `terminated` (failure); 90 steps:
    `truncated`; physics blow-up: `truncated` with `info["sim_unstable"]`.

    ## Arguments
    As `HanDD-AMP-v3` (`camera_crop` included: `None` = v2's full wrist view), without `net`.

    ## Version history
    As `HanDD-AMP`: v0 (initial release), v1 (success needs the plug inside the slot, not pushed
    down beside the housing), v2 (the paper's cycle time: to the latching step, a failure counts
    the 9 s horizon; the 500 Hz F/T stream; bounded velocity leads), v3 (the wrist image is the
    paper's local view, `camera_crop=LOCAL_VIEW`; v2 showed the full view). v0, v1 and v2 are still
    made with their own behaviour and warn naming v3.
    """

    def _make_action_spec(self) -> ActionSpec:
        v, w = self.net_params.max_lateral_speed, self.net_params.max_yaw_rate
        return ActionSpec(axes=("x", "y", "z", "a", "b", "c"), low=(-v, -v, -v, -w, -w, -w), high=(v, v, v, w, w, w))

    def _execute(self, action: np.ndarray):
        command = HybridCommand((V,) * 6, self.action_spec.to_setpoints(action))
        stats = self.sim.step(command)
        terminated = self.sim.is_latched() and not stats.unstable
        return [stats], terminated, bool(stats.unstable), {"outcome": "latched"} if terminated else {}
