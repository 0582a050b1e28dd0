"""Procedurally varied connectors and looks, for pretraining a wrist encoder that transfers.

The paper's encoder is a generic pretrained ResNet, never fitted to its connectors. Ours is
pretrained on simulated wrist images (``share_rl_algos.vision.pretrain``); for it to carry over
to connectors it never saw, its images vary what differs between connectors and cells:

- geometry (:func:`random_connector`): footprint, depth, keying ribs (one or two, on any face,
  anywhere along it), the latch (face, place, width, stiffness); the connectors named in
  ``held_out`` (by default the unseen variants Wide and TwinKey) are never drawn, nor anything
  close to them (:func:`resembles`);
- looks (:func:`randomize_appearance`, on a compiled model, per image): material colours and
  textures, light positions, directions and intensities, the wrist camera's pose (mounting
  tolerance) and the crop's centre.

Everything here is drawn from a ``numpy.random.Generator``, so a seed gives the same images.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from share_rl_envs.sim.connectors import FACES, TWIN_KEY, WIDE, ConnectorSpec, Key, Latch
from share_rl_envs.sim.scene import WRIST_CAMERA

#: The connectors the shipped encoder must never have seen (the zero-shot test connectors).
HELD_OUT: tuple[ConnectorSpec, ...] = (WIDE, TWIN_KEY)


@dataclass(frozen=True)
class Resemblance:
    """How close a drawn connector may come to a held-out one before it counts as that one.

    :param footprint_x: a drawn slot within this of a held-out slot's length (x) ...
    :param footprint_y: ... and of its width (y) has the held-out footprint, m.
    :param key_offset: keys on the same faces, each within this of the held-out key's place along
        its face, have the held-out keying, m.
    """

    footprint_x: float = 4.0e-3
    footprint_y: float = 2.5e-3
    key_offset: float = 3.0e-3


def resembles(spec: ConnectorSpec, other: ConnectorSpec, tol: Resemblance = Resemblance()) -> bool:
    """Whether ``spec`` has ``other``'s footprint or ``other``'s keying (see :class:`Resemblance`)."""
    footprint = abs(spec.size_x - other.size_x) < tol.footprint_x and abs(spec.size_y - other.size_y) < tol.footprint_y
    mine, theirs = sorted((k.face, k.offset) for k in spec.keys), sorted((k.face, k.offset) for k in other.keys)
    keying = (len(mine) == len(theirs) and [f for f, _ in mine] == [f for f, _ in theirs]
              and all(abs(a - b) < tol.key_offset for (_, a), (_, b) in zip(mine, theirs)))
    return footprint or keying


def _along(face: str, size_x: float, size_y: float) -> float:
    """Half length of a face along itself (an x face runs along y)."""
    return size_y / 2 if face in ("+x", "-x") else size_x / 2


def random_connector(rng: np.random.Generator, held_out: tuple[ConnectorSpec, ...] = HELD_OUT,
                     name: str = "procedural", max_tries: int = 1000) -> ConnectorSpec:
    """A plausible connector module and slot, unlike every connector in ``held_out``.

    Ranges (uniform): slot 22-50 x 12-24 mm (x the long side), 15-24 mm deep, plug 10-14 mm longer
    than the depth; one or two keying ribs (2-5 mm wide, 1-2 mm proud) on distinct faces, at least
    2 mm from a face's ends; one latch (5-10 mm wide, 1000-2000 N/m, 0.5-0.9 mm hook) on a face
    without a key.

    :raises RuntimeError: no connector unlike ``held_out`` within ``max_tries`` draws.
    """
    for _ in range(max_tries):
        size_y = rng.uniform(12e-3, 24e-3)
        size_x = rng.uniform(max(22e-3, size_y + 4e-3), 50e-3)
        depth = rng.uniform(15e-3, 24e-3)
        faces = [str(f) for f in rng.permutation(FACES)]
        keys = []
        for face in faces[: int(rng.integers(1, 3))]:
            width = rng.uniform(2e-3, 5e-3)
            room = _along(face, size_x, size_y) - width / 2 - 2e-3
            keys.append(Key(face=face, offset=float(rng.uniform(-room, room)), width=width,
                            depth=rng.uniform(1e-3, 2e-3)))
        latch_face = faces[len(keys)]
        latch_width = rng.uniform(5e-3, min(10e-3, 2 * _along(latch_face, size_x, size_y) - 4e-3))
        room = _along(latch_face, size_x, size_y) - latch_width / 2 - 2e-3
        latch = Latch(face=latch_face, offset=float(rng.uniform(-room, room)), width=latch_width,
                      stiffness=rng.uniform(1000.0, 2000.0), protrusion=rng.uniform(0.5e-3, 0.9e-3))
        spec = ConnectorSpec(name=name, size_x=size_x, size_y=size_y, depth=depth,
                             plug_height=depth + rng.uniform(10e-3, 14e-3), keys=tuple(keys), latches=(latch,),
                             latch_height=rng.uniform(2.0e-3, 2.8e-3),
                             description="procedurally drawn (share_rl_envs.sim.procedural)")
        if not any(resembles(spec, other) for other in held_out):
            return spec
    raise RuntimeError(f"no connector unlike {[c.name for c in held_out]} in {max_tries} draws: widen the ranges "
                       "or loosen Resemblance")


class Looks:
    """Randomizes the looks of one compiled scene before each render (:meth:`apply`), and restores them.

    :param model: the compiled model (``InsertionSim.model``); its visual fields are changed in place.
    :param keep_default: probability of an image with the default looks (the envs' own).
    """

    #: Materials whose colour is drawn anew, and the textures they may take.
    MATERIALS = ("housing", "housing_edge", "slot_floor", "latch", "plug", "plug_key", "table")

    def __init__(self, model: mujoco.MjModel, keep_default: float = 0.25) -> None:
        self.model = model
        self.keep_default = float(keep_default)
        self._materials = [model.material(n).id for n in self.MATERIALS]
        self._textures = [-1] + list(range(model.ntex))
        self._cam = model.camera(WRIST_CAMERA).id
        self._default = {name: getattr(model, name).copy()
                         for name in ("mat_rgba", "mat_texid", "mat_texrepeat", "light_pos", "light_dir",
                                      "light_diffuse", "cam_pos", "cam_quat", "cam_intrinsic")}
        self._headlight = (model.vis.headlight.ambient.copy(), model.vis.headlight.diffuse.copy())

    def restore(self) -> None:
        for name, value in self._default.items():
            getattr(self.model, name)[:] = value
        self.model.vis.headlight.ambient[:], self.model.vis.headlight.diffuse[:] = self._headlight

    def apply(self, rng: np.random.Generator) -> bool:
        """Draw new looks (or, with probability ``keep_default``, the defaults); returns whether drawn."""
        self.restore()
        if rng.random() < self.keep_default:
            return False
        m = self.model
        for mat in self._materials:
            if rng.random() < 0.7:
                m.mat_rgba[mat, :3] = rng.uniform(0.05, 0.95, 3)
            if rng.random() < 0.3:
                m.mat_texid[mat, 1] = self._textures[int(rng.integers(len(self._textures)))]
                m.mat_texrepeat[mat] = rng.uniform(1.0, 8.0, 2)
        m.light_pos[:] += rng.normal(0.0, 0.15, m.light_pos.shape)
        m.light_dir[:] += rng.normal(0.0, 0.3, m.light_dir.shape)
        m.light_diffuse[:] *= rng.uniform(0.4, 1.6, (m.nlight, 1))
        m.vis.headlight.ambient[:] = self._headlight[0] * rng.uniform(0.5, 1.5)
        m.vis.headlight.diffuse[:] = self._headlight[1] * rng.uniform(0.5, 1.5)
        # the camera's mounting tolerance: +-1.5 mm, +-1.5 deg, and the crop's centre +-2 % of the full view
        m.cam_pos[self._cam] += rng.normal(0.0, 1.5e-3, 3)
        quat = m.cam_quat[self._cam].copy()
        axis = rng.normal(0.0, 1.0, 3)
        tilt = np.empty(4)
        mujoco.mju_axisAngle2Quat(tilt, axis / np.linalg.norm(axis), np.radians(rng.normal(0.0, 1.5)))
        out = np.empty(4)
        mujoco.mju_mulQuat(out, quat, tilt)
        m.cam_quat[self._cam] = out
        sensor = m.cam_sensorsize[self._cam]
        if sensor[0] > 0:  # a cropped view: its centre moves by ~3 % of its side (~4 px)
            m.cam_intrinsic[self._cam, 2:] += rng.normal(0.0, 0.03, 2) * sensor
        return True
