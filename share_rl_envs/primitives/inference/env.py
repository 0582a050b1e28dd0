"""The AMP env with any MP-Net in place of the hand-written HanDD net (e.g. an inferred one).

:class:`InferredNetEnv` is ``ShareRL/HanDD-AMP`` (same cell, reset, observations, rewards, success
and cycle time) whose scripted primitives, learned primitive and action space come from the net
given: ``reset()`` runs the net's scripted primitives from its start to its learned primitive,
``step()`` drives the learned primitive with the action (its ``ActionSpec``) and, once its stop
condition fires, runs what follows to the end. The reset pose is the env's (the paper's MP6,
teleported); the net's reset primitive is not run.

    from share_rl_envs.primitives.inference.env import InferredNetEnv
    env = InferredNetEnv(net="net.yaml", connector="handd", vision=False)

It has no registered id yet (``ENTRY_POINT`` is what a registration would name).
"""

from __future__ import annotations

from pathlib import Path

from gymnasium.utils import EzPickle

from share_rl_envs.primitives import MPNet, MPNetRunner, NetSpecError
from share_rl_envs.primitives.primitive import ActionSpec
from share_rl_envs.primitives.stop_conditions import TimeLimit
from share_rl_envs.tasks.handd_amp import HanDDAMPEnv

ENTRY_POINT = "share_rl_envs.primitives.inference.env:InferredNetEnv"


def load_net(net: MPNet | dict | str | Path) -> MPNet:
    """An MP-Net from a net, its dict, YAML/JSON text or a ``.yaml``/``.yml``/``.json`` path."""
    if isinstance(net, MPNet):
        return net
    if isinstance(net, dict):
        return MPNet.from_dict(net)
    text = str(net)
    if text.strip().endswith(".json") or text.lstrip().startswith("{"):
        return MPNet.from_json(net)
    return MPNet.from_yaml(net)


class InferredNetEnv(HanDDAMPEnv):
    """``HanDD-AMP`` running ``net`` (see the module docstring); the other arguments are the AMP env's.

    :param net: an :class:`MPNet`, its dict, YAML/JSON text or a path to one.
    :raises NetSpecError: a net without a learned primitive, or with several (the env steps one).
    """

    def __init__(self, net: MPNet | dict | str | Path, **kwargs) -> None:
        given = load_net(net)
        if len(given.learned) != 1:
            raise NetSpecError(f"InferredNetEnv runs a net with exactly one learned primitive (the one the agent "
                               f"drives); net {given.name!r} has {list(given.learned) or 'none'}")
        self._given_net = given
        super().__init__(**kwargs)
        self.net = given
        self.runner = MPNetRunner(self.net, self.sim, self.np_random, {"success": self._classifier_hook})
        EzPickle.__init__(self, net=given.to_dict(), **kwargs)

    def _make_action_spec(self) -> ActionSpec:
        return self._given_net.action_spec

    @property
    def horizon(self) -> float:
        """The learned primitive's own time limit ends a rollout (the failure cycle time and the harness's
        evaluation use it); it replaces the hand-written net's AMP2 limit (9 s)."""
        limits = [c.seconds for c in self.net.primitives[self.net.learned[0]].stop if isinstance(c, TimeLimit)]
        steps = self.max_episode_steps * self.sim.config.ctrl_dt
        return min([steps, *limits])
