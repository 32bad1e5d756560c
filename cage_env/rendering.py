"""Off-screen MuJoCo rendering: one lazily created GL context per scene, depth in metres.

- The GL context is created on the first render, never in ``__init__``: a process that forks
  (``multiprocessing`` "fork" workers, Gymnasium's async vector env) must not hold one.
- Fork safety: before any ``os.fork`` this module frees the contexts of every live
  :class:`GLRenderer` and, if this module initialised the EGL display, terminates it; parent and
  child then recreate theirs lazily on their next render (about 50-250 ms, once). Without this a
  forked child that renders hangs inside Mesa. EGL displays opened by other code are left
  alone (a fork after those may still hang: use the "spawn" or "forkserver" start method).
- A missing GL backend raises :class:`GLBackendError`, naming ``MUJOCO_GL`` and the Debian
  packages to install.

Depth: MuJoCo renders reversed-Z into a ``[0, 1]`` buffer (1 at the near plane, 0 at the far
plane with ``mjDEPTH_ZEROFAR``); :meth:`GLRenderer.render_depth` inverts the projection,
``z = far * near / (near + b * (far - near))``, and returns the z-depth in metres.
"""

from __future__ import annotations

import os
import sys
import weakref

import mujoco
import numpy as np

from .errors import GL_INSTALL_HINT as _INSTALL_HINT
from .errors import GLBackendError

__all__ = ["MAX_IMAGE_SIDE", "GLBackendError", "GLRenderer"]

#: The largest off-screen buffer side, pixels, that cage_env asks of OpenGL (its image sizes are
#: checked against it when a scene is built). Mesa's llvmpipe and NVIDIA allow renderbuffers of
#: 16384 or more, but MuJoCo's multisampled colour and depth buffers grow with the area (a
#: 20000 x 20000 buffer fails as "framebuffer is not complete"); 4096 renders in a few seconds on
#: llvmpipe.
MAX_IMAGE_SIDE = 4096

_LIVE: weakref.WeakSet = weakref.WeakSet()
_STATE = {"we_opened_egl_display": False}


class GLRenderer:
    """Renders one ``MjModel``/``MjData`` from its fixed cameras, off screen.

    Parameters
    ----------
    model : mujoco.MjModel
        Its ``vis.global_.offwidth/offheight`` bound the image sizes.

    A renderer holds a GL context and MuJoCo C structures, so it cannot be copied or pickled
    (``copy.deepcopy`` and ``pickle`` raise ``TypeError``); copy or pickle the env instead, which
    rebuilds its scene from its constructor arguments.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self._model = model
        self._gl = None
        self._con: mujoco.MjrContext | None = None
        self._scene = mujoco.MjvScene(model, maxgeom=max(64, 4 * model.ngeom))
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = [1, 1, 1, 0, 0, 0]  # group 5 holds the hidden prisms
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._buffers: dict[tuple, np.ndarray] = {}
        _LIVE.add(self)

    # ------------------------------------------------------------------ context
    @property
    def has_context(self) -> bool:
        return self._con is not None

    def _ensure_context(self) -> None:
        if self._con is not None:
            self._gl.make_current()
            return
        backend = os.environ.get("MUJOCO_GL", "")
        try:
            from mujoco import gl_context
        except Exception as err:  # pragma: no cover - depends on the system
            raise GLBackendError(
                f"could not import MuJoCo's GL backend (MUJOCO_GL={backend!r}): "
                f"{err}. {_INSTALL_HINT}"
            ) from err
        cls = getattr(gl_context, "GLContext", None)
        if cls is None:
            raise GLBackendError(
                f"MuJoCo has no GL backend (MUJOCO_GL={backend!r}). {_INSTALL_HINT}"
            )
        chosen = getattr(cls, "__module__", "")
        if backend.lower() == "egl" and "egl" not in chosen:
            raise GLBackendError(
                f"MUJOCO_GL={backend!r} but MuJoCo picked the {chosen!r} backend: mujoco was "
                f"imported before MUJOCO_GL was set. Set MUJOCO_GL=egl in the environment, or "
                f"import cage_env before mujoco. {_INSTALL_HINT}"
            )
        egl = sys.modules.get("mujoco.egl")
        display_was_open = egl is not None and getattr(egl, "EGL_DISPLAY", None) is not None
        w, h = self._model.vis.global_.offwidth, self._model.vis.global_.offheight
        try:
            gl = cls(w, h)
            gl.make_current()
            con = mujoco.MjrContext(self._model, mujoco.mjtFontScale.mjFONTSCALE_150)
        except Exception as err:
            raise GLBackendError(
                f"could not create an OpenGL context for MuJoCo "
                f"(MUJOCO_GL={backend!r}): {type(err).__name__}: {err}. "
                f"{_INSTALL_HINT}"
            ) from err
        egl = sys.modules.get("mujoco.egl")
        if not display_was_open and egl is not None and getattr(egl, "EGL_DISPLAY", None):
            _STATE["we_opened_egl_display"] = True
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, con)
        con.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._gl, self._con = gl, con

    def release(self) -> None:
        """Free the GL context (a later render recreates it). Safe to call repeatedly."""
        con, gl = self._con, self._gl
        self._con = self._gl = None
        if con is not None:
            try:
                gl.make_current()
                con.free()
            except Exception:  # pragma: no cover - best effort at teardown
                pass
        if gl is not None:
            try:
                gl.free()
            except Exception:  # pragma: no cover
                pass

    close = release

    def __del__(self) -> None:
        # Never raise or print at teardown: the object may be partly initialised (an exception
        # in __init__) or the interpreter may be shutting down.
        if "_con" not in self.__dict__ or "_gl" not in self.__dict__:
            return
        try:
            self.release()
        except Exception:  # pragma: no cover - best effort at teardown
            pass

    def __reduce_ex__(self, protocol):
        raise TypeError(
            "a GLRenderer holds a GL context and cannot be copied or pickled; copy "
            "or pickle the ThreeFingerCageEnv instead (it is rebuilt from its "
            "constructor arguments)"
        )

    def upload_mesh(self, mesh_id: int) -> None:
        """Send ``model.mesh_vert``/``mesh_normal`` of one mesh to the GPU. Without a context
        yet, nothing to do: the context uploads the current meshes when created."""
        if self._con is not None:
            self._gl.make_current()
            mujoco.mjr_uploadMesh(self._model, self._con, mesh_id)

    # ------------------------------------------------------------------ rendering
    def _render(self, data: mujoco.MjData, cam_id: int, width: int, height: int, depth: bool):
        m = self._model
        if width > m.vis.global_.offwidth or height > m.vis.global_.offheight:
            raise ValueError(
                f"image {width}x{height} exceeds the off-screen buffer "
                f"{m.vis.global_.offwidth}x{m.vis.global_.offheight}"
            )
        self._ensure_context()
        self._cam.fixedcamid = cam_id
        mujoco.mjv_updateScene(
            m, data, self._option, None, self._cam, mujoco.mjtCatBit.mjCAT_ALL, self._scene
        )
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = depth
        self._scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = depth
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = not depth
        rect = mujoco.MjrRect(0, 0, width, height)
        mujoco.mjr_render(rect, self._scene, self._con)
        key = (width, height, depth)
        buf = self._buffers.get(key)
        if buf is None:
            buf = np.empty(
                (height, width) if depth else (height, width, 3),
                dtype=np.float32 if depth else np.uint8,
            )
            self._buffers[key] = buf
        if depth:
            mujoco.mjr_readPixels(None, buf, rect, self._con)
        else:
            mujoco.mjr_readPixels(buf, None, rect, self._con)
        return buf[::-1]  # OpenGL rows run bottom-up

    def render_depth(self, data: mujoco.MjData, cam_id: int, width: int, height: int):
        """``(height, width)`` float32 z-depth in metres seen by camera ``cam_id``."""
        b = self._render(data, cam_id, width, height, True).astype(np.float64)
        extent = self._model.stat.extent
        near = self._model.vis.map.znear * extent
        far = self._model.vis.map.zfar * extent
        return (far * near / (near + b * (far - near))).astype(np.float32)

    def render_rgb(self, data: mujoco.MjData, cam_id: int, width: int, height: int):
        """``(height, width, 3)`` uint8 colour image seen by camera ``cam_id`` (a new array)."""
        return np.ascontiguousarray(self._render(data, cam_id, width, height, False))


def _release_all_before_fork() -> None:
    for r in list(_LIVE):
        r.release()
    egl = sys.modules.get("mujoco.egl")
    if _STATE["we_opened_egl_display"] and egl is not None and getattr(egl, "EGL_DISPLAY", None):
        try:
            egl.EGL.eglTerminate(egl.EGL_DISPLAY)
        finally:
            egl.EGL_DISPLAY = None
            _STATE["we_opened_egl_display"] = False


if hasattr(os, "register_at_fork"):
    os.register_at_fork(before=_release_all_before_fork)
