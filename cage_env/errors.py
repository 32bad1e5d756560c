"""Errors of cage_env that are not plain ``ValueError``s."""

from __future__ import annotations

__all__ = ["GL_INSTALL_HINT", "GLBackendError"]

GL_INSTALL_HINT = (
    "Headless rendering needs MUJOCO_GL=egl (set before mujoco is first imported; cage_env sets "
    "it when unset) and the EGL/Mesa system libraries: on Debian/Ubuntu "
    "`apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1`. "
    "Alternatively MUJOCO_GL=osmesa with `apt-get install libosmesa6`."
)


class GLBackendError(RuntimeError):
    """No OpenGL backend could be created (or imported) for MuJoCo's renderer."""
