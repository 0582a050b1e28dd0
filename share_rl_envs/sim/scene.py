"""Compose the insertion scene with ``mujoco.MjSpec``: housing + slot, plug, wrist, F/T sensor, camera.

The arena (options, lights, materials) comes from ``assets/mjcf/arena.xml``;
everything whose shape depends on the connector variant, the clearance and the
chamfer is generated here.

Physics settings (chosen by measurement; ``tests/sim/test_physics.py`` re-checks
the outcomes, ``benchmarks/physics_throughput.py`` the cost):

* ``timestep=0.002`` (500 Hz, the paper's impedance rate), ``integrator=implicitfast``
  so actuator damping is integrated implicitly (an explicit 500 Hz loop diverges
  once ``dt*kd/m >= 2``, which the light rotational axes hit first).
* Stiff contacts ``solref="0.004 1"``, ``solimp="0.99 0.999 0.0005 0.5 2"``: with
  MuJoCo's default softness the plug sinks 0.13-0.21 mm into a wall, as much as
  the clearance, and fakes insertions. With these settings a resting or sliding
  plug penetrates 1-30 um; impacts add about ``0.37 * v * 4 ms`` (a 5 N push at
  80 mm/s reached 0.11 mm), so force pushes are damped to <= 20 mm/s at 5 N
  (``DEFAULT_KD_FORCE``) and the tests assert 0.05 mm at the primitives' speeds.
  0.004 s is the smallest time constant MuJoCo accepts at dt = 2 ms (2 dt).
* The chamfer meets the wall face exactly and its top edge sits 0.01 mm below the
  housing's top face: a 0.02 mm setback ledge jammed plugs at the chamfer's foot,
  and a coplanar mesh edge under a resting plug gave 17-40 N contact spikes.
* ``margin=0`` (a margin eats the 0.2 mm clearance and was 3-4x slower),
  ``cone=elliptic``, friction 0.3, ``condim=3``: box-box patches give several
  contact points, which already resist twisting; ``condim=4`` added 30 % solver
  cost and changed no outcome of the physics tests.
* Collision filtering by bitmask: fixed/housing geoms ``contype=1, conaffinity=2``,
  plug geoms ``contype=2, conaffinity=1`` - only plug-vs-environment pairs are
  ever tested, which keeps ``mj_step`` at ~15-20 us.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from share_rl_envs._gl import configure_gl

configure_gl()

import mujoco  # noqa: E402

from share_rl_envs._assets import asset_path  # noqa: E402
from share_rl_envs.sim.connectors import FACES, ConnectorSpec, get_connector  # noqa: E402

ENV_GEOM = dict(contype=1, conaffinity=2)
PLUG_GEOM = dict(contype=2, conaffinity=1)
NO_COLLISION = dict(contype=0, conaffinity=0)

# Wrist: a floating 6-DoF body standing in for the UR3e's last links + flange.
# 2 kg and ~0.01 kg m^2 are of the order of a UR3e's reflected Cartesian
# inertia near the tool (payload class 3 kg); gravity is compensated as the
# robot's own controller does.
WRIST_MASS = 2.0
WRIST_INERTIA = (0.006, 0.006, 0.004)
WRIST_COM_HEIGHT = 0.03  # above the F/T sensor
PLUG_DENSITY = 1500.0
# MuJoCo's contact stiffness scales with the effective mass of the contact: a
# 10 g hook let the plug sink 0.3 mm into it. An armature (reflected inertia of
# the hook's spring mechanism, no weight) of 0.5 kg keeps the penetration < 0.02 mm.
LATCH_ARMATURE = 0.5
# The chamfer's lower edge meets the wall face exactly. A 0.02 mm setback (meant to
# spare a plug sliding along the wall the extra edge contacts) left a flat ledge that
# caught a plug corner 0.22 mm off axis and jammed it at the chamfer's foot.
CHAMFER_SETBACK = 0.0
# The chamfer prism's top edge sits this far below the housing's top face, so a plug
# resting on the top face touches one flat box, not also the coplanar mesh edge (those
# flickering box-mesh contacts gave 17-40 N spikes under a force-limited push).
CHAMFER_DROP = 0.01e-3

# Actuator index order == task-frame axis order.
AXES = ("x", "y", "z", "a", "b", "c")

# Names used by the simulation to look things up.
TCP_SITE = "tcp_ctrl"
#: The plug's tip on the plug body (only with a compliant grasp; with the rigid one it is the TCP).
PLUG_TIP_SITE = "plug_tip"
TASK_FRAME_SITE = "task_frame"
FT_SITE = "ft"
WRIST_CAMERA = "wrist_cam"
#: The policy's local view (the paper: wrist images "cropped and downsampled to a local view"): a
#: square crop of the full wrist view, (centre u, centre v, side) as fractions of its width and
#: height (u right, v down). It keeps the plug's tip and the slot's mouth at every AMP2 height
#: (rows 0.2-0.9 of the full view) and drops the far housing wall and the table above them.
LOCAL_VIEW = (0.5, 0.55, 0.7)


def check_crop(crop) -> tuple[float, float, float]:
    """``crop`` as ``(u, v, side)`` floats, or ``ValueError`` naming what is wrong (and how to fix it)."""
    wrong = ValueError(f"camera_crop={crop!r} must be (u, v, side) fractions of the full view, e.g. {LOCAL_VIEW}, "
                       "or None for the full view (three finite numbers)")
    if isinstance(crop, (str, bytes)) or any(isinstance(c, (str, bytes)) for c in np.atleast_1d(np.asarray(crop, dtype=object))):
        raise wrong
    try:
        u, v, side = (float(c) for c in crop)
    except (TypeError, ValueError):
        raise wrong from None
    if not np.isfinite([u, v, side]).all():
        raise wrong
    if not 0.05 <= side <= 1.0:
        raise ValueError(f"camera_crop side {side!r} must be in [0.05, 1] (a fraction of the full view)")
    if min(u, v) - side / 2 < -1e-9 or max(u, v) + side / 2 > 1 + 1e-9:
        raise ValueError(f"camera_crop={crop!r} reaches outside the full view: need side/2 <= u, v <= 1 - side/2")
    return u, v, side


def crop_intrinsics(fovy_deg: float, crop: tuple[float, float, float], focal: float = 0.01) -> tuple[list, list]:
    """Sensor size and principal point (MuJoCo camera ``sensorsize``, ``principal``, same units as
    ``focal``) of a pinhole camera that images exactly ``crop`` of a square ``fovy_deg`` view."""
    u, v, side = check_crop(crop)
    full = 2.0 * focal * np.tan(np.radians(fovy_deg) / 2.0)
    return [side * full, side * full], [(u - 0.5) * full, (v - 0.5) * full]


@dataclass(frozen=True)
class GraspCompliance:
    """A compliant grasp: the plug held by fingers that hang from the wrist on a spring-damper per axis
    (three slides, three hinges about the F/T sensor's point), as pads and fingers hold a real plug. Not
    used by any registered env (their grasp is rigid).

    The fingers are a body of their own (``grasp``: ``fingers_mass`` kg, ``fingers_inertia`` kg m^2
    about each axis, gravity-compensated like the wrist) carrying the joints and the F/T site, the plug
    fixed below it. So the modelled sensor sits where a wrist sensor sits, behind the springs: it reads
    the force they pass on, not each contact impulse (``benchmarks/sliding_contact.py``), and, as a wrist
    sensor does, the inertia of what hangs below it (fingers and plug, ~0.53 kg, times their
    acceleration). The contact itself can be larger than the reading. Depth and seating are judged at
    the plug's own tip (``PLUG_TIP_SITE``), which lags the wrist's TCP by the springs' deflection.

    The fingers' mass is also the mass the contact acts on, and MuJoCo's contact stiffness scales with it:
    with the ~25 g plug alone on the springs a resting plug sank 0.1 mm into the housing and its reading
    rang by +-0.9 N around a 2 N push.

    :param linear_stiffness: N/m per translation axis (2 N push: 0.1 mm of deflection at the default).
    :param angular_stiffness: N m/rad per rotation axis.
    :param damping_ratio: of each spring with the mass (or inertia) it moves.
    :param fingers_mass: the fingers' mass, kg.
    :param fingers_inertia: the fingers' rotational inertia about each axis, kg m^2.
    """

    linear_stiffness: float = 2.0e4
    angular_stiffness: float = 20.0
    damping_ratio: float = 1.0
    fingers_mass: float = 0.5
    fingers_inertia: float = 5.0e-4

    def __post_init__(self) -> None:
        for name in ("linear_stiffness", "angular_stiffness", "damping_ratio", "fingers_mass", "fingers_inertia"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"GraspCompliance.{name} must be > 0, got {value!r}")


@dataclass(frozen=True)
class SceneConfig:
    """Parameters that change the generated geometry.

    :param connector: variant name or spec (see ``share_rl_envs.sim.connectors``).
    :param clearance: radial (per-side) clearance between plug and slot, m; 0.1-0.6 mm.
    :param chamfer: 45 deg entry chamfer on the slot's top edges, m; 0 = sharp edge.
    :param timestep: physics step, s (<= 2 ms).
    :param camera_fovy: vertical field of view of the full wrist view, deg.
    :param camera_crop: the part of the full view the wrist camera renders, ``(u, v, side)``
        fractions (:data:`LOCAL_VIEW`; ``None`` = the full view). Rendered through the camera's
        intrinsics (sensor size and principal point), so a 128 px frame of the crop equals the
        crop of a larger full frame, downsampled, at the cost of a 128 px render.
    :param grasp: a :class:`GraspCompliance` between wrist and plug; ``None`` (every env's) = rigid.
    """

    connector: str | ConnectorSpec = "handd"
    clearance: float = 0.2e-3
    chamfer: float = 1.0e-3
    timestep: float = 0.002
    camera_fovy: float = 55.0
    camera_crop: tuple[float, float, float] | None = LOCAL_VIEW
    grasp: GraspCompliance | None = None

    def __post_init__(self) -> None:
        get_connector(self.connector)
        if not 0.05e-3 <= self.clearance <= 1.0e-3:
            raise ValueError(f"clearance={self.clearance!r} m is outside the supported range [5e-05, 0.001] m")
        if not 0.0 <= self.chamfer <= 3.0e-3:
            raise ValueError(f"chamfer={self.chamfer!r} m is outside the supported range [0, 0.003] m")
        if not 0 < self.timestep <= 0.002:
            raise ValueError(f"timestep={self.timestep!r} s must be in (0, 0.002]")
        if not 10.0 <= self.camera_fovy <= 120.0:
            raise ValueError(f"camera_fovy={self.camera_fovy!r} deg must be in [10, 120]")
        if self.camera_crop is not None:
            check_crop(self.camera_crop)

    @property
    def spec(self) -> ConnectorSpec:
        return get_connector(self.connector)


# --- face geometry -------------------------------------------------------------------------------

_FACE_AXES = {
    # face: (normal axis index, normal sign, along-face axis index)
    "+x": (0, 1.0, 1),
    "-x": (0, -1.0, 1),
    "+y": (1, 1.0, 0),
    "-y": (1, -1.0, 0),
}


def _face_point(face: str, n: float, t: float, z: float) -> np.ndarray:
    """World point at distance ``n`` along the face's outward normal, ``t`` along it, height ``z``."""
    ni, sign, ti = _FACE_AXES[face]
    p = np.zeros(3)
    p[ni] = sign * n
    p[ti] = t
    p[2] = z
    return p


def _face_box(face: str, n0: float, n1: float, t0: float, t1: float, z0: float, z1: float):
    """Centre and half sizes of an axis-aligned box given in face coordinates."""
    lo = _face_point(face, n0, t0, z0)
    hi = _face_point(face, n1, t1, z1)
    return (lo + hi) / 2, np.abs(hi - lo) / 2


def _prism_vertices(face: str, profile_nz: list[tuple[float, float]], t0: float, t1: float, origin=None):
    """Vertices of a prism: a (normal, z) polygon extruded along the face from t0 to t1."""
    pts = [_face_point(face, n, t, z) for t in (t0, t1) for n, z in profile_nz]
    pts = np.array(pts)
    if origin is not None:
        pts = pts - origin
    return pts.ravel().tolist()


def _segments(t0: float, t1: float, cuts: list[tuple[float, float, float]]):
    """Split [t0, t1] at groove cuts (a, b, recess) into (a, b, recess) segments."""
    out, cursor = [], t0
    for a, b, recess in sorted(cuts):
        if a > cursor:
            out.append((cursor, a, 0.0))
        out.append((a, b, recess))
        cursor = b
    if cursor < t1:
        out.append((cursor, t1, 0.0))
    return out


# --- builders ------------------------------------------------------------------------------------


def _add_housing(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    c = cfg.spec
    hx, hy = c.size_x / 2, c.size_y / 2
    half = {"+x": hx, "-x": hx, "+y": hy, "-y": hy}
    other = {"+x": hy, "-x": hy, "+y": hx, "-y": hx}
    T, D, ch = c.wall, c.depth, cfg.chamfer
    housing = spec.worldbody.add_body(name="housing")
    z_top = -ch
    n_geom = 0

    for face in ("+x", "-x", "+y", "-y"):
        hn, ht = half[face], other[face]
        # x walls own the corners; y walls span only the opening.
        t0, t1 = (-ht - T, ht + T) if face in ("+x", "-x") else (-ht, ht)
        cuts = [
            (k.offset - k.width / 2 - k.groove_play, k.offset + k.width / 2 + k.groove_play, k.depth + k.groove_play)
            for k in c.keys
            if k.face == face
        ]
        for a, b, recess in _segments(t0, t1, cuts):
            centre, size = _face_box(face, hn + recess, hn + T, a, b, -D, z_top)
            housing.add_geom(
                name=f"wall{n_geom}", type=mujoco.mjtGeom.mjGEOM_BOX, pos=centre, size=size,
                material="housing", **ENV_GEOM,
            )
            n_geom += 1
            if ch > 0:
                ta = a - ch if a == t0 else a
                tb = b + ch if b == t1 else b
                centre, size = _face_box(face, hn + recess + ch, hn + T, ta, tb, -ch, 0.0)
                housing.add_geom(
                    name=f"top{n_geom}", type=mujoco.mjtGeom.mjGEOM_BOX, pos=centre, size=size,
                    material="housing", **ENV_GEOM,
                )
                mesh_name = f"chamfer{n_geom}"
                n0 = hn + recess + CHAMFER_SETBACK
                spec.add_mesh(
                    name=mesh_name,
                    uservert=_prism_vertices(
                        face, [(n0, -ch), (n0 + ch, -CHAMFER_DROP), (n0 + ch, -ch)], ta, tb
                    ),
                )
                housing.add_geom(
                    name=f"chamfer_geom{n_geom}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh_name,
                    material="housing_edge", **ENV_GEOM,
                )
            n_geom += 1

    # Slot floor: the rigid stop at full depth.
    housing.add_geom(
        name="slot_floor", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[0, 0, -D - 2.5e-3],
        size=[hx + T, hy + T, 2.5e-3], material="slot_floor", **ENV_GEOM,
    )

    z_latch = -D + c.latch_height
    for i, latch in enumerate(c.latches):
        hn = half[latch.face]
        origin = _face_point(latch.face, hn, latch.offset, z_latch)
        body = housing.add_body(name=f"latch{i}", pos=origin)
        ni, sign, _ = _FACE_AXES[latch.face]
        axis = np.zeros(3)
        axis[ni] = sign  # q > 0: hook pushed back into the wall
        body.add_joint(
            name=f"latch{i}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis, range=[0.0, latch.protrusion + cfg.clearance + 0.5e-3],
            stiffness=latch.stiffness, springref=-latch.preload, damping=latch.damping, armature=LATCH_ARMATURE,
            solref_limit=[0.004, 1.0], solimp_limit=[0.99, 0.999, 0.0005, 0.5, 2],
        )
        e = latch.protrusion + cfg.clearance  # out of the wall face
        # Profile in (normal, z), origin on the wall face at the hook's flat lower face:
        # flat bottom (holds the plug), a 0.1 mm land and a 34 deg lead-in on top (pushed back by
        # the plug). A 0.3 mm land with a 45 deg ramp gave 7.5 N snap-in peaks at 0.2 mm clearance, this 4.5 N.
        profile = [(3e-3, 0.0), (-e, 0.0), (-e, 0.1e-3), (0.0, 0.1e-3 + 1.5 * e), (3e-3, 0.1e-3 + 1.5 * e)]
        profile = [(hn + n, z_latch + z) for n, z in profile]
        mesh_name = f"latch_mesh{i}"
        spec.add_mesh(
            name=mesh_name,
            uservert=_prism_vertices(
                latch.face, profile, latch.offset - latch.width / 2, latch.offset + latch.width / 2, origin=origin
            ),
        )
        body.add_geom(
            name=f"latch_geom{i}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh_name, material="latch",
            mass=0.01, **ENV_GEOM,
        )


def _add_wrist_and_plug(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    c = cfg.spec
    H = c.plug_height
    px, py = c.half_extents(cfg.clearance)
    wrist = spec.worldbody.add_body(name="wrist", pos=[0, 0, H + 0.03], gravcomp=1.0)
    wrist.add_freejoint(name="wrist")
    wrist.explicitinertial = True
    wrist.mass = WRIST_MASS
    wrist.ipos = [0, 0, WRIST_COM_HEIGHT]
    wrist.inertia = list(WRIST_INERTIA)
    wrist.add_geom(name="ft_sensor_vis", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.02, 0.006, 0],
                   pos=[0, 0, 0.006], material="sensor", **NO_COLLISION)
    wrist.add_geom(name="flange_vis", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.032, 0.02, 0],
                   pos=[0, 0, 0.032], material="wrist", **NO_COLLISION)
    wrist.add_site(name=TCP_SITE, pos=[0, 0, -H], size=[1e-3, 0, 0])
    # Wrist camera: offset to +y, looking down past the plug at the slot.
    look = np.array([0.0, -0.05, -0.055])
    z_cam = -look / np.linalg.norm(look)
    x_cam = np.array([1.0, 0.0, 0.0])
    y_cam = np.cross(z_cam, x_cam)
    cam = wrist.add_camera(name=WRIST_CAMERA, pos=[0, 0.05, 0.015])
    cam.fovy = cfg.camera_fovy
    if cfg.camera_crop is not None:
        cam.focal_length = [0.01, 0.01]
        cam.sensor_size, cam.principal_length = crop_intrinsics(cfg.camera_fovy, cfg.camera_crop, 0.01)
    cam.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
    cam.alt.xyaxes = [*x_cam, *y_cam]

    if cfg.grasp is None:  # rigid: the sensor on the plug itself
        plug = wrist.add_body(name="plug", pos=[0, 0, -H], gravcomp=1.0)
        plug.add_site(name=FT_SITE, pos=[0, 0, H], size=[2e-3, 0, 0])
    else:  # the sensor on the sprung fingers, the plug fixed below them
        fingers = _add_grasp_body(wrist, cfg.grasp)
        fingers.add_site(name=FT_SITE, pos=[0, 0, 0], size=[2e-3, 0, 0])
        plug = fingers.add_body(name="plug", pos=[0, 0, -H], gravcomp=1.0)
        # the plug's own tip: the wrist's TCP leads it by the springs' deflection, so depth and seating read this
        plug.add_site(name=PLUG_TIP_SITE, pos=[0, 0, 0], size=[1e-3, 0, 0])
    latch_faces = {latch.face for latch in c.latches}
    notch_depth = max((latch.protrusion for latch in c.latches), default=0.0) + cfg.clearance + 0.3e-3
    z_low = c.lower_section_height
    z_notch = z_low + c.notch_height

    def box(name, x0, x1, y0, y1, z0, z1, material="plug"):
        plug.add_geom(
            name=name, type=mujoco.mjtGeom.mjGEOM_BOX, pos=[(x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2],
            size=[(x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2], material=material, density=PLUG_DENSITY,
            **PLUG_GEOM,
        )

    # One main box carries every face without a latch, so a plug pressed on a wall
    # makes one box-box contact patch (4 points) instead of one per section; each
    # latch face gets a plate below and above the notch the hook snaps into.
    shrink = {f: (notch_depth if f in latch_faces else 0.0) for f in FACES}
    box("plug_body", -px + shrink["-x"], px - shrink["+x"], -py + shrink["-y"], py - shrink["+y"], 0.0, H)
    for face in latch_faces:
        ni, sign, _ = _FACE_AXES[face]
        lo, hi = (px, py)[ni] - notch_depth, (px, py)[ni]
        n0, n1 = sorted((sign * lo, sign * hi))
        for part, (z0, z1) in (("below", (0.0, z_low)), ("above", (z_notch, H))):
            if ni == 0:
                box(f"plug_plate_{face}_{part}", n0, n1, -py, py, z0, z1)
            else:
                box(f"plug_plate_{face}_{part}", -px, px, n0, n1, z0, z1)
    for i, key in enumerate(c.keys):
        ni, sign, _ = _FACE_AXES[key.face]
        face_half = px if ni == 0 else py
        n0, n1 = face_half, face_half + key.depth
        t0, t1 = key.offset - key.width / 2, key.offset + key.width / 2
        if ni == 0:
            x0, x1 = sorted((sign * n0, sign * n1))
            box(f"plug_key{i}", x0, x1, t0, t1, key.start, H, material="plug_key")
        else:
            y0, y1 = sorted((sign * n0, sign * n1))
            box(f"plug_key{i}", t0, t1, y0, y1, key.start, H, material="plug_key")


def _add_grasp_body(wrist, grasp: GraspCompliance):
    """The fingers (:class:`GraspCompliance`): a body at the F/T sensor's point (the wrist's origin) on three
    sprung slides and three sprung hinges; damping is set once the model is compiled (:func:`_damp_grasp`)."""
    fingers = wrist.add_body(name="grasp", pos=[0, 0, 0], gravcomp=1.0)
    fingers.explicitinertial = True
    fingers.mass = grasp.fingers_mass
    fingers.ipos = [0, 0, 0]
    fingers.inertia = [grasp.fingers_inertia] * 3
    for i, axis in enumerate(("x", "y", "z")):
        direction = np.eye(3)[i]
        fingers.add_joint(name=f"grasp_slide_{axis}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=direction,
                          stiffness=grasp.linear_stiffness)
        fingers.add_joint(name=f"grasp_hinge_{axis}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=direction,
                          stiffness=grasp.angular_stiffness)
    return fingers


def _damp_grasp(model: mujoco.MjModel, grasp: GraspCompliance) -> None:
    """Each grasp joint's damping: ``damping_ratio`` x critical for its spring and the mass (or inertia about the
    hinge) it moves, fingers and plug, from MuJoCo's own joint-space inertia at the rest pose."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    inertia = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, inertia)
    for j in range(model.njnt):
        name = model.joint(j).name
        if name.startswith("grasp_"):
            dof = model.jnt_dofadr[j]
            model.dof_damping[dof] = 2.0 * grasp.damping_ratio * np.sqrt(model.jnt_stiffness[j] * inertia[dof, dof])


def _add_sensors_and_actuators(spec: mujoco.MjSpec) -> None:
    spec.worldbody.add_site(name=TASK_FRAME_SITE, pos=[0, 0, 0], size=[1e-3, 0, 0])
    spec.add_sensor(name="ft_force", type=mujoco.mjtSensor.mjSENS_FORCE, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname=FT_SITE)
    spec.add_sensor(name="ft_torque", type=mujoco.mjtSensor.mjSENS_TORQUE, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname=FT_SITE)
    for i, axis in enumerate(AXES):
        gear = np.zeros(6)
        gear[i] = 1.0
        limit = 30.0 if i < 3 else 10.0
        act = spec.add_actuator(name=f"act_{axis}", target=TCP_SITE, trntype=mujoco.mjtTrn.mjTRN_SITE)
        act.refsite = TASK_FRAME_SITE
        act.gear = gear
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.gainprm = np.r_[1.0, np.zeros(9)]
        act.biasprm = np.zeros(10)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-limit, limit]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE


def build_spec(cfg: SceneConfig, ft_history: int = 0) -> mujoco.MjSpec:
    """The full scene as an editable ``MjSpec``.

    :param cfg: the scene.
    :param ft_history: samples of the F/T sensors MuJoCo keeps in ``MjData.history`` (0 = none).
    """
    spec = mujoco.MjSpec.from_file(str(asset_path("mjcf", "arena.xml")))
    spec.option.timestep = cfg.timestep
    spec.modelname = f"share_rl_{cfg.spec.name}"
    _add_housing(spec, cfg)
    _add_wrist_and_plug(spec, cfg)
    _add_sensors_and_actuators(spec)
    for sensor in spec.sensors:
        if sensor.name in ("ft_force", "ft_torque"):
            sensor.nsample = int(ft_history)
    return spec


def build_model(cfg: SceneConfig | None = None, ft_history: int = 0) -> mujoco.MjModel:
    """Compile the scene for ``cfg`` (defaults: HanDD, 0.2 mm clearance, 1 mm chamfer).

    :param ft_history: see :func:`build_spec`.
    """
    cfg = cfg or SceneConfig()
    model = build_spec(cfg, ft_history).compile()
    if cfg.grasp is not None:
        _damp_grasp(model, cfg.grasp)
    return model
