"""Infer an MP-Net from unstructured (6-DoF) demonstrations.

The paper leaves it as future work: a person writes the net (``tasks/handd_net.py``). Here the
demonstrations are segmented at contact, force and velocity events into phases
(:mod:`~share_rl_envs.primitives.inference.segment`), the phases are aligned across demos, each
axis of each phase gets a mode and setpoint, the axes on which the demos disagree become the
learned ones, and the stop conditions are the measurements that change where the next phase starts
(:mod:`~share_rl_envs.primitives.inference.fit`). The result is a validated
:class:`~share_rl_envs.primitives.MPNet` written as commented YAML.

    from share_rl_envs.registration import env_id
    from share_rl_envs.primitives.inference import record_demos, infer_net

    demos = record_demos(env_id("handd", "6DoF"), 20)           # SpaceMousePerson, privileged pose
    result = infer_net(demos, name="handd_inferred")
    result.write("net.yaml"); print(result.summary)

or ``share-rl infer-net --demos 20 --connector handd --out net.yaml``. See ``docs/mpnet_inference.md``.
"""

from share_rl_envs.primitives.inference.build import InferenceResult, infer_net
from share_rl_envs.primitives.inference.demonstrator import SpaceMouseOperator, SpaceMousePerson
from share_rl_envs.primitives.inference.demos import (
                                                      Demo,
                                                      InferenceError,
                                                      demos_from_dataset,
                                                      demos_from_episodes,
                                                      record_demos,
)
from share_rl_envs.primitives.inference.fit import InferenceConfig

__all__ = [
    "Demo",
    "InferenceConfig",
    "InferenceError",
    "InferenceResult",
    "SpaceMouseOperator",
    "SpaceMousePerson",
    "demos_from_dataset",
    "demos_from_episodes",
    "infer_net",
    "record_demos",
]
