"""One offscreen camera for every image size the robot takes.

``mujoco.Renderer`` makes its own OpenGL context and MuJoCo render context
(``MjrContext``: the scene's meshes and textures uploaded, shaders compiled, about
0.15 s each) for one image size, so a world that takes its still picture at 240 x 320
and its tracking frames at 60 x 80 paid for two. :class:`OffscreenCamera` keeps one of
each and renders any size that fits its offscreen framebuffer into a viewport of that
size, with the steps of ``mujoco.Renderer`` (MuJoCo 3-4: the same scene update, the
same segmentation and depth conversions), so the images are the same pixels.

Segmentation drawings have a render context of their own, a *plain* one: without the
model's shadow map (4096 x 4096) and without multisampling, neither of which such a
drawing uses (it draws flat id colours with multisampling off, so every sample of a pixel
is the pixel's), set up from the model compiled without its textures when one is given
(``plain_model``: it samples no texture either). Colour and depth-only images have the
*full* context, made at the first one. With llvmpipe (software OpenGL) the plain context
saves the resolve of the multisampled buffer at every read, about a third of a tracking
frame's cost, and a command that only segments never pays for the full one: the first
texture a process uploads costs about 0.09 s (llvmpipe compiles the shader that makes its
mipmaps), the shadow map most of the rest.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class OffscreenCamera:
    """A fixed camera of a MuJoCo model rendering colour, depth or segmentation images.

    Parameters
    ----------
    mj : module
        The ``mujoco`` module.
    model : mujoco.MjModel
        Its offscreen framebuffer (``vis.global_.offwidth/offheight``) is enlarged to
        ``shape`` when smaller.
    camera_id : int
        The model camera that looks.
    shape : tuple of int
        (height, width) of the largest image to be rendered; larger ones make a new
        render context.
    max_geom : int
        Geoms the scene can hold (``mujoco.Renderer``'s default).
    plain_model : mujoco.MjModel, optional
        ``model`` compiled without its textures, for the plain context of segmentation
        drawings (default: ``model`` itself).
    """

    def __init__(self, mj: Any, model: Any, camera_id: int, shape: tuple[int, int], max_geom: int = 10000,
                 plain_model: Any = None) -> None:
        self._mj = mj
        self._model = model
        self._plain_model = model if plain_model is None else plain_model
        self._gl: Any = None
        # "plain" (segmentation) and "full" (colour, depth): context and (height, width)
        self._contexts: dict[str, tuple[Any, tuple[int, int]]] = {}
        self._current = ""  # the context that drew last
        self._scene = mj.MjvScene(model=model, maxgeom=max_geom)
        self._option = mj.MjvOption()
        self._camera = mj.MjvCamera()
        self._camera.fixedcamid = int(camera_id)
        self._camera.type = mj.mjtCamera.mjCAMERA_FIXED
        g = model.vis.global_
        g.offwidth, g.offheight = max(int(shape[1]), g.offwidth), max(int(shape[0]), g.offheight)
        from mujoco import gl_context

        if getattr(gl_context, "GLContext", None) is None:
            raise RuntimeError("mujoco found no OpenGL backend (set MUJOCO_GL to egl or osmesa)")
        self._gl = gl_context.GLContext(g.offwidth, g.offheight)
        self._gl.make_current()
        self._context(g.offheight, g.offwidth, full=False)  # fails here when there is no OpenGL

    @property
    def scene(self):
        """The ``MjvScene`` of the last :meth:`update` (its flags can be changed before
        :meth:`render`)."""
        return self._scene

    def _context(self, h: int, w: int, full: bool) -> Any:
        """The full or the plain render context for an image of (``h``, ``w``), made when
        first needed and again, larger, when the image does not fit."""
        if self._gl is None:
            raise RuntimeError("the camera was closed")
        mj = self._mj
        kind = "full" if full else "plain"
        have = self._contexts.get(kind)
        if have is not None and h <= have[1][0] and w <= have[1][1]:
            if self._current != kind:  # the other context drew last: draw into this one's buffer
                self._gl.make_current()
                mj.mjr_setBuffer(mj.mjtFramebuffer.mjFB_OFFSCREEN.value, have[0])
                self._current = kind
            return have[0]
        g, q = self._model.vis.global_, self._model.vis.quality
        self._free_context(kind)
        g.offwidth, g.offheight = max(w, g.offwidth), max(h, g.offheight)
        self._gl.make_current()
        source = self._model if full else self._plain_model
        if source is not self._model:  # the same buffers as the model's own
            source.vis.global_.offwidth, source.vis.global_.offheight = g.offwidth, g.offheight
        qs = source.vis.quality
        size, samples = q.shadowsize, q.offsamples
        qs.shadowsize, qs.offsamples = (size, samples) if full else (0, 0)
        try:
            # The smallest font: no text is ever drawn on these images, and the font
            # textures of mujoco.Renderer's 150 % scale are the largest part of a context's
            # set-up after the model's own textures; the pixels are the same (tests/world/physics).
            ctx = mj.MjrContext(source, mj.mjtFontScale.mjFONTSCALE_50.value)
        finally:
            q.shadowsize, q.offsamples = size, samples
            if source is not self._model:
                qs.shadowsize, qs.offsamples = size, samples
        mj.mjr_setBuffer(mj.mjtFramebuffer.mjFB_OFFSCREEN.value, ctx)
        ctx.readDepthMap = mj.mjtDepthMap.mjDEPTH_ZEROFAR
        self._contexts[kind] = (ctx, (g.offheight, g.offwidth))
        self._current = kind
        return ctx

    def update(self, data: Any) -> None:
        """Take the scene from ``data`` (the model's state) as the camera sees it."""
        mj = self._mj
        mj.mjv_updateScene(self._model, data, self._option, None, self._camera, mj.mjtCatBit.mjCAT_ALL.value,
                           self._scene)

    def render(self, shape: tuple[int, int], mode: str = "rgb") -> np.ndarray:
        """The image of the last :meth:`update` at ``shape`` (height, width).

        ``mode`` ``"rgb"``: (h, w, 3) uint8; ``"depth"``: (h, w) float32 metres along the
        optical axis; ``"segmentation"``: (h, w, 2) int32 (object id, object type), -1
        for the background.
        """
        if mode not in ("rgb", "depth", "segmentation"):
            raise ValueError(f"the mode of OffscreenCamera.render must be rgb, depth or segmentation; got {mode!r}")
        rgb, depth = self._draw(shape, ids=mode != "rgb", rgb=mode != "depth", depth=mode == "depth")
        if mode == "depth":
            assert depth is not None
            return depth
        assert rgb is not None
        return self._segments(rgb) if mode == "segmentation" else rgb

    def render_segmentation_and_depth(self, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`render` ``"segmentation"`` and ``"depth"`` of one drawing: the depth
        buffer of the segmentation pass is the depth pass's (both draw flat id colours;
        the depth does not depend on shadows or reflections either, which a segmentation
        may switch off), so one draw and one read give both."""
        rgb, depth = self._draw(shape, ids=True, rgb=True, depth=True)
        assert rgb is not None and depth is not None
        return self._segments(rgb), depth

    def _draw(self, shape: tuple[int, int], *, ids: bool, rgb: bool, depth: bool):
        mj = self._mj
        h, w = int(shape[0]), int(shape[1])
        ctx = self._context(h, w, full=not ids)
        flags = self._scene.flags.copy()
        try:
            if ids:  # as mujoco.Renderer draws segmentation and depth
                self._scene.flags[mj.mjtRndFlag.mjRND_SEGMENT] = True
                self._scene.flags[mj.mjtRndFlag.mjRND_IDCOLOR] = True
            self._gl.make_current()
            rect = mj.MjrRect(0, 0, w, h)
            mj.mjr_render(rect, self._scene, ctx)
            colour = np.empty((h, w, 3), dtype=np.uint8) if rgb else None
            z = np.empty((h, w), dtype=np.float32) if depth else None
            mj.mjr_readPixels(colour, z, rect, ctx)
            # OpenGL's rows run bottom to top
            return (None if colour is None else np.flipud(colour).copy(),
                    None if z is None else np.flipud(self._metres(z)).copy())
        finally:
            np.copyto(self._scene.flags, flags)

    def _metres(self, buf: np.ndarray) -> np.ndarray:
        """Depth buffer values as metres along the optical axis (``mujoco.Renderer``'s
        conversion: float32 clipping planes, float64 arithmetic, float32 result)."""
        extent = self._model.stat.extent
        znear = np.float32(self._model.vis.map.znear * extent)
        zfar = np.float32(self._model.vis.map.zfar * extent)
        z = buf.astype(np.float64)
        if self._scene.camera[0].orthographic:
            z = zfar - z * (zfar - znear)
        else:  # reversed Z: undo the perspective projection
            c = np.float32(-0.5) * (-(zfar + znear) / (zfar - znear)) - np.float32(0.5)
            d = np.float32(-0.5) * (-(np.float32(2) * zfar * znear) / (zfar - znear))
            z = d / (z + c)
        return z.astype(np.float32)

    def _segments(self, rgb: np.ndarray) -> np.ndarray:
        """(object id, object type) of each pixel from the id colours of a segmentation
        drawing (-1 for the background)."""
        im = rgb.astype(np.uint32)
        segid = im[:, :, 0] + im[:, :, 1] * (2 ** 8) + im[:, :, 2] * (2 ** 16)
        n = self._scene.ngeom
        table = np.full((n + 1, 2), -1, dtype=np.int32)
        visible = [g for g in self._scene.geoms[:n] if g.segid != -1]
        ids = np.array([g.segid + 1 for g in visible], np.int32)
        table[ids, 0] = np.array([g.objid for g in visible], np.int32)
        table[ids, 1] = np.array([g.objtype for g in visible], np.int32)
        return table[segid]

    def _free_context(self, kind: str | None = None) -> None:
        """Free the render context of ``kind`` ("plain" or "full"; None: both)."""
        for k in [kind] if kind is not None else list(self._contexts):
            have = self._contexts.pop(k, None)
            if have is not None:
                self._gl.make_current()
                have[0].free()
                if self._current == k:
                    self._current = ""

    def close(self) -> None:
        """Free the render contexts, then the OpenGL context (on this thread)."""
        if self._gl is not None:
            self._free_context()
            self._gl.free()
        self._gl = None
