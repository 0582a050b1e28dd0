"""The opt-in compliant grasp: sprung fingers between wrist and plug carry the sensor; every env keeps the rigid grasp."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from share_rl_envs.core.controller import AxisMode, HybridCommand
from share_rl_envs.sim.insertion_sim import InsertionSim, SimConfig
from share_rl_envs.sim.scene import FT_SITE, GraspCompliance, SceneConfig, build_model

P, V, F = AxisMode.POSITION, AxisMode.VELOCITY, AxisMode.FORCE


def test_the_default_scene_has_a_rigid_grasp():
    model = build_model(SceneConfig())
    assert not any(model.joint(j).name.startswith("grasp_") for j in range(model.njnt))
    assert model.site_bodyid[model.site(FT_SITE).id] == model.body("plug").id


def test_a_compliant_grasp_is_sprung_critically_damped_fingers_about_the_sensor():
    grasp = GraspCompliance()
    model = build_model(SceneConfig(grasp=grasp))
    fingers = model.body("grasp").id
    joints = [model.joint(j) for j in range(model.njnt) if model.joint(j).name.startswith("grasp_")]
    assert len(joints) == 6 and all(j.bodyid[0] == fingers for j in joints)
    assert model.site_bodyid[model.site(FT_SITE).id] == fingers and model.body("plug").parentid[0] == fingers
    assert model.body_mass[fingers] == grasp.fingers_mass
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    inertia = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, inertia)
    for j in joints:  # every spring critically damped with the mass or inertia it moves
        d = j.dofadr[0]
        assert model.dof_damping[d] == pytest.approx(2 * np.sqrt(j.stiffness[0] * inertia[d, d]), rel=1e-9)
        assert np.allclose(data.xanchor[j.id], data.site_xpos[model.site(FT_SITE).id])  # about the sensor's point
    slide = model.joint("grasp_slide_z").dofadr[0]
    assert inertia[slide, slide] == pytest.approx(grasp.fingers_mass + model.body("plug").subtreemass[0])


def test_the_sensor_behind_the_springs_reads_what_they_pass_on():
    """A wrist sensor: the reading is the springs' and dampers' force, also while the plug slides under friction."""
    sim = InsertionSim(SimConfig(scene=SceneConfig(grasp=GraspCompliance())))
    sim.reset((20e-3, 0.0, 0.5e-3))  # on the housing's top, away from the slot
    z = sim.model.jnt_dofadr[sim.model.joint("grasp_slide_z").id]
    for _ in range(6):
        sim.step(HybridCommand((V, V, F, P, P, V), (6e-3, 0.0, -2.0, 0.0, 0.0, 0.0)))
        spring = -(sim.data.qfrc_spring[z] + sim.data.qfrc_damper[z])
        assert sim.contact_wrench()[2] == pytest.approx(spring, abs=1e-3)


@pytest.mark.parametrize("rotvec", [(0.0, 0.0, 0.0), (0.25, -0.15, 0.6)])
def test_a_free_plug_in_a_compliant_grasp_reads_nothing_once_tared(rotvec):
    """Held still, level or tilted (the centre of mass then levers about the sensor), it reads 0."""
    sim = InsertionSim(SimConfig(scene=SceneConfig(grasp=GraspCompliance())))
    sim.reset((0.0, 0.0, 0.02), rotvec)
    for _ in range(8):
        sim.step(HybridCommand((P,) * 6, (0.0, 0.0, 0.02, *rotvec)))
    assert np.abs(sim.contact_wrench()).max() < 2e-3


def test_depth_is_the_plugs_own_under_a_compliant_grasp():
    """Pressed on the housing's top, the wrist's TCP sinks by the springs' deflection; the plug does not."""
    sim = InsertionSim(SimConfig(scene=SceneConfig(grasp=GraspCompliance())))
    sim.reset((20e-3, 0.0, 0.5e-3))
    for _ in range(5):
        sim.step(HybridCommand((V, V, F, P, P, V), (0.0, 0.0, -6.0, 0.0, 0.0, 0.0)))
    assert -sim.tcp_pose6()[2] > 0.2e-3  # the TCP (the wrist's) went below the top face ...
    assert abs(sim.insertion_depth()) < 0.05e-3 and not sim.is_seated()  # ... the plug's tip stays on it


def test_grasp_parameters_are_checked():
    with pytest.raises(ValueError, match="linear_stiffness"):
        GraspCompliance(linear_stiffness=0.0)


def test_an_env_takes_a_compliant_grasp_and_names_a_wrong_one():
    import gymnasium as gym

    import share_rl_envs  # noqa: F401

    env = gym.make("ShareRL/HanDD-AMP-v3", vision=False, grasp=GraspCompliance())
    assert env.unwrapped.sim.model.body("grasp").mass[0] == GraspCompliance().fingers_mass
    with pytest.raises(TypeError, match="GraspCompliance"):
        gym.make("ShareRL/HanDD-AMP-v3", vision=False, grasp="soft")
