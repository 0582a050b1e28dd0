"""``ShareRL/HanDD-AMP-v3``: the paper's structured insertion task (the learned primitive AMP2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from gymnasium.utils import EzPickle

from share_rl_envs.primitives import ActionSpec, MPNet, MPNetRunner, NetSpecError, TimeLimit
from share_rl_envs.sim.insertion_sim import StepStats
from share_rl_envs.tasks.handd_net import amp_action_spec, handd_net
from share_rl_envs.tasks.insertion_env import InsertionEnv


class HanDDAMPEnv(InsertionEnv):
    """
    ## Description
    Insert a HanDD-like connector module (34 x 16 mm, 0.2 mm radial clearance, 1 mm chamfer,
    keyed, snap-in latch) with the paper's MP-Net (`share_rl_envs.tasks.handd_net`). The agent
    only acts in the learned primitive **AMP2**: reset (MP6, teleported) and approach (MP1) run
    inside `reset()`, snap-in (MP3) and hold (MP4) inside the `step()` that ends AMP2.

    ## Action space
    `Box(-1, 1, (3,), float32)`: `(vx, vy, wc)` scaled linearly to +-20 mm/s, +-20 mm/s,
    +-0.75 rad/s (task frame). z is pushed down with 2 N (at most 10 mm/s in free space),
    a and b are held at 0 by the controller (MP1 levelled them on the way down). NaN/inf or a wrong shape raise `ValueError`; values outside [-1, 1] are clipped
    and the clipped action is reported as `info["executed_action"]`.

    ## Observation space
    `Dict`:

    | key | shape | content |
    | --- | --- | --- |
    | `image` | (128, 128, 3) uint8 | wrist camera, the paper's local view: a crop of the full wrist view around the plug's tip and the slot's mouth (`camera_crop`; absent with `vision=False`) |
    | `state` | (2, 9) float32 | 2 stacked frames of TCP pose without the learned axes' absolute positions (z [mm], a, b [deg]) + twist (vx, vy, vz [mm/s], wa, wb, wc [deg/s]) |
    | `wrench` | (2, 6) float32 | 2 stacked F/T readings (the latest 500 Hz sample, 200 Hz bandwidth, noise), reaction on the tool, task frame about the TCP [N, Nm]; +z when pressing down |

    Task frame: origin at the centre of the slot opening, +z up; the seat is at z = -20 mm.

    ## Rewards
    `reward="sparse"` (default): 1 on the step that ends with the plug latched, else 0 (a
    `success_classifier(obs) -> probability` replaces the privileged signal when given).
    `reward="dense"`: -|z - z_seat| in cm every step. Both are always in `info`.

    ## Episode end
    | event | flag |
    | --- | --- |
    | AMP2 stops (4 mm above the seat or learned termination), then MP3/MP4 run: latched | `terminated`, success |
    | MP3 times out (not latched) / plug left the workspace | `terminated`, failure |
    | AMP2's 9 s limit (90 steps) | `truncated` |
    | physics blow-up | `truncated`, `info["sim_unstable"] = True` |

    ## Info
    `is_success`, `primitive`, `cycle_time` (the paper's: on the last step, s from the rollout
    start, approach included, to AMP2's success condition - the snap-in that follows is not
    counted - or, for a failure, to the horizon: approach + 9 s; while running, the time so far),
    `full_cycle_time` (everything, snap-in and hold included), `reward_sparse`, `reward_dense`,
    `max_abs_wrench` (the F/T reading over every 500 Hz sample of the step),
    `max_abs_contact_wrench` (the unfiltered contact wrench), `mean_abs_wrench` (the mean |reading| over
    those samples), `active_limits`, `max_limit_excess` (|commanded| minus the limit), `max_reading_excess`
    (|reading| minus the limit in force at its sample) (per axis, during the step), `executed_action`, `intervention` (set by wrappers), `sim_unstable`, `outcome`
    (on the last step: "latched", "not_latched", "missed_slot", "timeout", "left_workspace" or "sim_unstable").

    ## Deviations from the paper
    - MP6 is a teleport in simulation (a latched plug cannot be pulled out: the hook holds it).
    - Reset heights are from the seated pose (5 mm above the housing for HanDD), raised when a
      tilted plug would otherwise start inside the housing.
    - MP3 runs with an 8 N adaptive contact limit on z (the hook needs 4-7 N to pass).
    - The snap-in (MP3) runs after AMP2's success condition, as a scripted primitive: AMP2's 2 N
      push cannot pass the latch hook (4-7 N), and the paper's 3.5 s cycle time leaves no room
      for MP3's 1 mm/s over the last 4 mm (docs/environments.md, "Cycle time").

    ## Arguments
    `connector` ("handd" | "wide" | "twin_key"), `clearance` (m), `chamfer` (m), `limiter`
    ("adaptive" | "static" | "reference_error"), `limiter_kwargs`, `sensor_noise`, `vision`,
    `image_size`, `frame_stack`, `pose_in_state` ("unlearned" | "all" | "none"), `reward`,
    `success_classifier`, `max_episode_steps`, `reset_noise_scale` (1 = paper), `render_mode`,
    `render_size`, `require_in_slot` (`False` = v0's success check), `ft_bandwidth_hz` (Hz; `None`
    = v1's instantaneous reading at the 100 Hz limiter ticks), `force_speed_limit` (m/s; `None` =
    v1's pure force law), `position_speed_limit` (m/s; `None` = v1's stepped position targets),
    `bounded_velocity_lead` (`False` = v1's lead), `level_on_approach`
    (`False` = v1's MP1, which keeps the reset tilt), `paper_cycle_time` (`False` = v1's
    `cycle_time`, everything up to the episode end), `camera_crop` (the part of the full 55 deg
    wrist view that `image` shows, `(u, v, side)` fractions of its width and height: centre, u right
    and v down, and side; default `share_rl_envs.sim.scene.LOCAL_VIEW` = `(0.5, 0.55, 0.7)`; `None` =
    v2's full view), `grasp` (default `None`, rigid, as every version has it: a
    `share_rl_envs.sim.scene.GraspCompliance` holds the plug on sprung fingers that carry the F/T
    sensor, an experiment towards a later version, docs/physics.md "Sliding contact"). The arguments
    of an older version together give its behaviour and warn (`OutdatedEnvWarning`).

    `net` (default `None`: the paper's hand-written net above): another MP-Net with exactly one
    learned primitive (an `MPNet`, its dict, YAML/JSON text or a path), e.g. one inferred from
    demonstrations (`share_rl_envs.primitives.inference`, docs/mpnet_inference.md). `reset()` runs
    its scripted primitives from its start to the learned one, the action space is the learned
    primitive's, and that primitive's time limit is the horizon; cell, reset pose (MP6),
    observations, rewards and success stay the env's. The net's own reset primitive is not run.

    ## Version history
    (the table in `share_rl_envs/registration.py`; every version stays registered)
    - v0: initial release. Still made, with its own success check (`require_in_slot=False`), and
      warns (`OutdatedEnvWarning`) naming the newest id and every change since (so do v1 and v2).
    - v1: success needs the plug inside the slot (centre within 1 mm of the slot axis at full depth);
      v0 also counted a plug pushed down beside the housing, where no latch is touched, as inserted.
      Still made, with its own behaviour.
    - v2: the paper's cycle time (to the success condition; a failure counts the horizon), and
      contact forces bounded at impact: a 500 Hz F/T stream through a 200 Hz low-pass, FORCE axes
      at most 10 mm/s in free space (a -50 N push met the housing with 143 N, now 13 N), position
      targets interpolated at 10 mm/s (a 10 mm target step hit a stop with 161 N, now 12 N), velocity
      targets lead by at most the contact force, MP1 levels a and b (v1 rotated a plug resting on
      a corner at AMP2's start: 74 N on TwinKey). Still made, with its own behaviour.
    - v3: the wrist image is the paper's local view, a crop of the full view around the plug's tip
      and the slot's mouth (`camera_crop=LOCAL_VIEW`, rendered at 128 x 128 through the camera's
      intrinsics); v2 showed the full 55 deg view (`camera_crop=None`). Only the image changed: a
      `vision=False` rollout is the same in v2 and v3 (docs/environments.md, "The local view").
    """

    def __init__(self, net: MPNet | dict | str | Path | None = None, **kwargs) -> None:
        given = None if net is None else MPNet.load(net)
        if given is not None and len(given.learned) != 1:
            raise NetSpecError(f"the AMP env runs a net with exactly one learned primitive (the one the agent "
                               f"drives); net {given.name!r} has {list(given.learned) or 'none'}")
        self._given_net = given
        super().__init__(**kwargs)
        self.net = handd_net(self.net_params) if given is None else given
        self.runner = MPNetRunner(self.net, self.sim, self.np_random, {"success": self._classifier_hook})
        if given is not None:  # the net travels as a dict: pickles, forked vector envs, env specs
            EzPickle.__init__(self, net=given.to_dict(), **kwargs)

    def _classifier_hook(self, obs) -> float:
        return 0.0 if self.success_classifier is None else float(self.success_classifier(obs))

    def _make_action_spec(self) -> ActionSpec:
        if self._given_net is not None:
            return self._given_net.action_spec
        return amp_action_spec(self.net_params)

    @property
    def horizon(self) -> float:
        """The learned primitive's own time limit (AMP2's 9 s) ends a rollout before a longer step limit would."""
        if self._given_net is None:
            return min(super().horizon, self.net_params.amp_time_limit)
        learned = self.net.primitives[self.net.learned[0]]
        return min([super().horizon, *(c.seconds for c in learned.stop if isinstance(c, TimeLimit))])

    def _primitive_name(self) -> str:
        return self.runner.current or ""

    def _after_teleport(self) -> list[StepStats]:
        self.runner.rng = self.np_random
        self.runner.enter(self.net.start)
        return [r.stats for r in self.runner.run_scripted()]

    def _ready(self) -> bool:
        return not self.runner.finished and self.runner.primitive.is_learned

    def _execute(self, action: np.ndarray):
        runner = self.runner
        stats = [runner.advance(action)]
        extra: dict = {}
        if stats[0].unstable:
            return stats, False, True, extra
        fired = runner.check(self._peek_observation())
        if fired is None:
            return stats, False, False, extra
        extra["outcome"] = fired.outcome
        if fired.truncates:
            return stats, False, True, extra
        self._condition_time = self.sim.time  # AMP2's success condition; the snap-in (MP3) and hold follow
        runner.transition(fired)
        stats += [r.stats for r in runner.run_scripted()]
        extra["outcome"] = self._attempt_outcome()
        return stats, True, False, extra

    def _attempt_outcome(self) -> str:
        """What the snap-in (MP3) made of AMP2's exit, which is "inserted" wherever the plug went down.

        ``"latched"`` (the success), ``"missed_slot"`` (the plug centre ended outside the slot opening,
        e.g. pushed down beside the housing) or ``"not_latched"`` (in the slot, the snap-in timed out).
        """
        if self.sim.is_latched():
            return "latched"
        x, y = self.sim.tcp_pose6()[:2]  # MP3 and MP5 hold x and y, so this is where the plug went down
        if abs(x) > self.connector.size_x / 2 or abs(y) > self.connector.size_y / 2:
            return "missed_slot"
        return "not_latched"

    def _peek_observation(self):
        """The observation a learned termination sees (only built when a classifier is attached)."""
        if self.success_classifier is None:
            return None
        return self._stack(list(self._frames)[1:] + [self._frame()])
