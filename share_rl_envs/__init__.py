"""ShareRL environment suite: force-aware, tight-clearance connector insertion in MuJoCo.

Importing this package configures a headless OpenGL backend (``MUJOCO_GL=egl``)
when none is set and no display exists, so import it before ``mujoco``.
"""

from share_rl_envs._gl import configure_gl as _configure_gl

_configure_gl()

__version__ = "0.1.0"


def _register() -> None:
    """Register every ShareRL/* id with a string entry point (importing this package stays cheap)."""
    from gymnasium.envs.registration import register, registry

    amp, six = "share_rl_envs.tasks.handd_amp:HanDDAMPEnv", "share_rl_envs.tasks.handd_6dof:HanDD6DoFEnv"
    ids = {
        "ShareRL/HanDD-AMP-v1": (amp, {}),
        "ShareRL/HanDD-6DoF-v1": (six, {}),
        "ShareRL/HanDD-AMP-NoVision-v1": (amp, {"vision": False}),
        "ShareRL/Wide-AMP-v1": (amp, {"connector": "wide"}),
        "ShareRL/TwinKey-AMP-v1": (amp, {"connector": "twin_key"}),
        "ShareRL/Wide-6DoF-v1": (six, {"connector": "wide"}),
        "ShareRL/TwinKey-6DoF-v1": (six, {"connector": "twin_key"}),
    }
    for env_id, (entry_point, kwargs) in ids.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point, kwargs=kwargs)


_register()

#: Every registered ShareRL environment id.
ENV_IDS = (
    "ShareRL/HanDD-AMP-v1",
    "ShareRL/HanDD-6DoF-v1",
    "ShareRL/HanDD-AMP-NoVision-v1",
    "ShareRL/Wide-AMP-v1",
    "ShareRL/TwinKey-AMP-v1",
    "ShareRL/Wide-6DoF-v1",
    "ShareRL/TwinKey-6DoF-v1",
)
