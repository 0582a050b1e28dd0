"""The opt-in compliant grasp: six sprung joints between wrist and plug; every env keeps the rigid grasp."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from share_rl_envs.sim.scene import FT_SITE, GraspCompliance, SceneConfig, build_model


def test_the_default_scene_has_a_rigid_grasp():
    model = build_model(SceneConfig())
    assert not any(model.joint(j).name.startswith("grasp_") for j in range(model.njnt))


def test_a_compliant_grasp_adds_critically_damped_springs_about_the_sensor():
    grasp = GraspCompliance()
    model = build_model(SceneConfig(grasp=grasp))
    joints = [model.joint(j) for j in range(model.njnt) if model.joint(j).name.startswith("grasp_")]
    assert len(joints) == 6
    slide = model.joint("grasp_slide_z")
    assert slide.stiffness[0] == grasp.linear_stiffness and slide.armature[0] == grasp.linear_armature
    plug_mass = model.body("plug").subtreemass[0]
    dof = slide.dofadr[0]
    # critical damping 2 sqrt(k m) of the spring with the plug and the armature (damping ratio 1)
    assert model.dof_damping[dof] == pytest.approx(2 * np.sqrt(grasp.linear_stiffness * (plug_mass + grasp.linear_armature)),
                                                   rel=1e-6)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    inertia = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, inertia)
    for j in joints:  # every spring critically damped with its own mass or inertia about its axis
        d = j.dofadr[0]
        assert model.dof_damping[d] == pytest.approx(2 * np.sqrt(j.stiffness[0] * inertia[d, d]), rel=1e-9)
        assert np.allclose(data.xanchor[j.id], data.site_xpos[model.site(FT_SITE).id])  # about the sensor's point


def test_grasp_parameters_are_checked():
    with pytest.raises(ValueError, match="linear_stiffness"):
        GraspCompliance(linear_stiffness=0.0)
