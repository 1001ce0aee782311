"""One offscreen GL context for many `ChimeWorld` models.

Creating a `mujoco.Renderer` (GL context + `MjrContext`) costs ~0.1 s, 25x the 4 ms render of a
128 x 128 frame; every scene is its own model, so a job that renders one frame per scene (a
perception set, a suite of trials) would spend its time making contexts. A `SharedRenderer` is
made once and renders any model whose GPU-side assets match the first one's: the `MjrContext`
holds textures, meshes, height fields, skins and the offscreen buffer, which the chime worlds
of one `WorldConfig` share (the skybox is their only texture; they have no meshes). The scene
graph (`MjvScene`) is filled from each model and data at render time, so geometry, lights and
cameras come from the model rendered. A model with other assets is refused, not drawn wrong.
"""

from __future__ import annotations

import hashlib

import mujoco
import numpy as np

MAX_GEOMS = 2000


def asset_signature(model: mujoco.MjModel) -> str:
    """What an `MjrContext` uploads from a model, as a digest: two models with equal signatures
    can share one context."""
    h = hashlib.sha256()
    for count in (
        model.ntex,
        model.nmesh,
        model.nhfield,
        model.nskin,
        model.vis.quality.shadowsize,
        model.vis.quality.offsamples,
        model.vis.global_.offwidth,
        model.vis.global_.offheight,
    ):
        h.update(int(count).to_bytes(8, "little"))
    for array in (model.tex_data, model.tex_width, model.tex_height, model.tex_type, model.mesh_vert, model.hfield_data):
        h.update(np.ascontiguousarray(array).tobytes())
    return h.hexdigest()


class SharedRenderer:
    """Renders (H, W, 3) uint8 frames of any model with `template`'s asset signature. Close it
    (or use it as a context manager) to release the GL context."""

    def __init__(self, template: mujoco.MjModel, height: int, width: int):
        if width > template.vis.global_.offwidth or height > template.vis.global_.offheight:
            raise ValueError(
                f"frame {width}x{height} exceeds the model's offscreen buffer "
                f"{template.vis.global_.offwidth}x{template.vis.global_.offheight}"
            )
        self.height, self.width = height, width
        self.signature = asset_signature(template)
        self._gl = mujoco.GLContext(width, height)
        self._gl.make_current()
        self._context = mujoco.MjrContext(template, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._context)
        self._scene = mujoco.MjvScene(template, maxgeom=MAX_GEOMS)
        self._option = mujoco.MjvOption()
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._checked: mujoco.MjModel | None = template  # the last model whose signature matched (held, so it is that model)

    def __enter__(self) -> SharedRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Free the GL context (idempotent)."""
        if self._gl is not None:
            self._context.free()
            self._gl.free()
            self._gl = None

    def render(self, model: mujoco.MjModel, data: mujoco.MjData, camera: str) -> np.ndarray:
        """RGB frame (H, W, 3) uint8 of `data` seen from the model's named `camera`."""
        if self._gl is None:
            raise RuntimeError("SharedRenderer.render after close")
        if model is not self._checked:  # a world renders its one model many times: compare each model once
            if asset_signature(model) != self.signature:
                raise ValueError(
                    "SharedRenderer: this model's textures/meshes/offscreen buffer differ from the template's; "
                    "render it with its own mujoco.Renderer"
                )
            self._checked = model
        camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA.value, camera)
        if camera_id < 0:
            raise ValueError(f"SharedRenderer: the model has no camera {camera!r}")
        view = mujoco.MjvCamera()
        view.type = mujoco.mjtCamera.mjCAMERA_FIXED
        view.fixedcamid = camera_id
        self._gl.make_current()
        mujoco.mjv_updateScene(model, data, self._option, None, view, mujoco.mjtCatBit.mjCAT_ALL.value, self._scene)
        mujoco.mjr_render(self._rect, self._scene, self._context)
        frame = np.empty((self.height, self.width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(frame, None, self._rect, self._context)
        return np.flipud(frame).copy()
