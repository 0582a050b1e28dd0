"""The AMP env with any MP-Net in place of the hand-written HanDD net (e.g. an inferred one).

:class:`InferredNetEnv` is ``ShareRL/HanDD-AMP`` made with a ``net`` (the registered ids take the
same argument: ``gym.make("ShareRL/HanDD-AMP-v3", net="net.yaml")``): same cell, reset,
observations, rewards, success and cycle time; the scripted primitives, the learned primitive, the
action space and the horizon come from the net. ``reset()`` runs the net's scripted primitives from
its start to its learned primitive, ``step()`` drives the learned primitive with the action (its
``ActionSpec``) and, once its stop condition fires, runs what follows to the end. The reset pose is
the env's (the paper's MP6, teleported); the net's reset primitive is not run.

    from share_rl_envs.primitives.inference.env import InferredNetEnv
    env = InferredNetEnv(net="net.yaml", connector="handd", vision=False)
"""

from __future__ import annotations

from pathlib import Path

from share_rl_envs.primitives import MPNet
from share_rl_envs.tasks.handd_amp import HanDDAMPEnv


class InferredNetEnv(HanDDAMPEnv):
    """``HanDD-AMP`` running ``net`` (see the module docstring); the other arguments are the AMP env's.

    :param net: an :class:`MPNet`, its dict, YAML/JSON text or a path to one.
    :raises NetSpecError: a net without a learned primitive, or with several (the env steps one).
    """

    def __init__(self, net: MPNet | dict | str | Path, **kwargs) -> None:
        super().__init__(net=net, **kwargs)
