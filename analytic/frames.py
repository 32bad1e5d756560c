"""The env's action frame and the height frame of its observation, through a :class:`Camera`.

One home for the conversions that the env (:mod:`cage_env.env`), the agents
(:mod:`agents.frames`) and perception (:mod:`analytic.perception`) share.

Action frame
------------
An action is three ``(x, y)`` pairs in [-1, 1]: the pair is the image point
``u = (x + 1) / 2 * W`` columns from the left and ``v = (1 - y) / 2 * H`` rows from the top
(+x is image right, +y image up), and the finger goes where that point's ray meets the table.
:func:`action_to_world` (one action), :func:`actions_to_world` (a batch) and
:func:`world_to_action` convert; nothing is clipped unless asked.

Heights
-------
:func:`height_above_table` turns a z-depth image into the height above the table of the point
each pixel sees. **Missing readings** (depth NaN, inf, 0 or negative: the Kinect gives 0) have
no height; they get the value ``missing``: NaN by default (perception: a missing pixel is
neither table nor object), and ``missing=0.0`` for the env's uint8 observation, which encodes
them like the table.

>>> import numpy as np
>>> from analytic.camera import Camera
>>> cam = Camera.look_down(width=64, height=64, fov_y_rad=np.deg2rad(45), height_m=0.5)
>>> fingers = np.array([[0.0, 0.0], [0.05, 0.0], [0.0, 0.05]])  # (3, 2) world, metres
>>> a = world_to_action(fingers, cam)
>>> a.shape, a.dtype, bool(np.allclose(action_to_world(a, cam), fingers, atol=1e-7))
((6,), dtype('float32'), True)
>>> actions_to_world(np.stack([a, -a]), cam).shape
(2, 3, 2)
>>> depth = cam.depth_of_table(*cam.pixel_centres()) - 0.02  # a 2 cm slab on the table ...
>>> depth[0, 0] = 0.0  # ... and one missing reading
>>> h = height_above_table(depth, cam)
>>> bool(np.isnan(h[0, 0])), bool(np.allclose(h.flat[1:], 0.02))
(True, True)
>>> float(height_above_table(depth, cam, missing=0.0)[0, 0])
0.0
"""

from __future__ import annotations

import numpy as np

from .camera import Camera

__all__ = [
    "action_to_world",
    "actions_to_world",
    "height_above_table",
    "is_action_layout",
    "points_to_action",
    "world_to_action",
]


def _action_pixels(a: np.ndarray, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Continuous pixel ``(u, v)`` of action pairs ``a (..., 2)``."""
    u = (a[..., 0] + 1.0) * 0.5 * camera.width
    v = (1.0 - a[..., 1]) * 0.5 * camera.height
    return u, v


def is_action_layout(shape) -> bool:
    """Whether an array of this ``shape`` holds one action: ``(6,)`` or ``(3, 2)`` (one row
    per finger) once its axes of length 1 are dropped, so ``(1, 6)``, ``(6, 1)`` and ``(1, 3,
    2)`` are actions and ``(2, 3)`` is not (read row by row, it would mix the fingers).

    >>> is_action_layout((1, 6)), is_action_layout((1, 3, 2)), is_action_layout((2, 3))
    (True, True, False)
    """
    return tuple(d for d in shape if d != 1) in ((6,), (3, 2))


def _check_camera(camera) -> None:
    if not isinstance(camera, Camera):
        raise ValueError(f"camera must be an analytic.camera.Camera, got {type(camera).__name__}")


def action_to_world(action, camera: Camera) -> np.ndarray:
    """Finger positions ``(3, 2)`` (world frame, metres) of an action ``(6,)`` or ``(3, 2)``.

    Not clipped: values outside [-1, 1] are points outside the view (the env clips first).
    Raises ``ValueError`` unless the action is 6 finite numbers of one of those layouts
    (axes of length 1 aside, :func:`is_action_layout`; a ``(2, 3)`` array would be read row
    by row into the wrong fingers), or the camera is not a :class:`~analytic.camera.Camera`.
    """
    a = np.asarray(action, dtype=np.float64)
    if not np.all(np.isfinite(a)) or not is_action_layout(a.shape):
        raise ValueError(
            f"action must be 6 finite numbers laid out (6,) or (3, 2), with any axes of length "
            f"1 added, got shape {a.shape}"
        )
    _check_camera(camera)
    return camera.backproject_to_table(*_action_pixels(a.reshape(3, 2), camera))


def actions_to_world(actions, camera: Camera, *, clip: bool = False) -> np.ndarray:
    """Fingers ``(M, 3, 2)`` (world frame, metres) of actions ``(M, 6)`` or ``(M, 3, 2)``.

    The batched :func:`action_to_world`. ``clip=True`` first clips the actions to [-1, 1], as
    the env's ``step`` does. Raises ``ValueError`` for a wrong shape or non-finite values.

    >>> import numpy as np
    >>> cam = Camera.look_down(width=64, height=64, height_m=0.5)
    >>> w = actions_to_world(np.array([[0, 0, 2, 0, 0, 1]]), cam, clip=True)
    >>> bool(np.allclose(w[0, 1], action_to_world([0, 0, 1, 0, 0, 1], cam)[1]))
    True
    """
    a = np.asarray(actions, dtype=np.float64)
    if a.ndim not in (2, 3) or a.shape[1:] not in ((6,), (3, 2)):
        raise ValueError(f"actions must have shape (M, 6) or (M, 3, 2), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("actions contain NaN or inf")
    a = a.reshape(-1, 3, 2)
    _check_camera(camera)
    if clip:
        a = np.clip(a, -1.0, 1.0)
    return camera.backproject_to_table(*_action_pixels(a, camera))


def world_to_action(fingers, camera: Camera) -> np.ndarray:
    """Action ``(6,)`` float32 of fingers ``(3, 2)`` (world frame, metres) through ``camera``:
    the inverse of :func:`action_to_world`.

    Values outside [-1, 1] mean a finger outside the view (the env clips them); a finger
    behind the camera (a tilted camera that sees the horizon) has no place in the image and
    is a ``ValueError`` (:func:`points_to_action`).
    """
    f = np.asarray(fingers, dtype=np.float64)
    if f.shape != (3, 2) or not np.all(np.isfinite(f)):
        raise ValueError(f"fingers must be a finite (3, 2) array of metres, got shape {f.shape}")
    return points_to_action(f, camera).reshape(6).astype(np.float32)


def points_to_action(points, camera: Camera) -> np.ndarray:
    """Action-frame ``(n, 2)`` float64 of table points ``(n, 2)`` (world frame, metres): where
    each point appears in the image, as :func:`world_to_action` places fingers (an object's
    outline, for instance). ValueError unless ``points`` is a finite ``(n, 2)`` array, or
    when a point is not in front of the camera (its camera depth is not > 0: the perspective
    division would mirror it into the image).

    >>> from analytic.camera import Camera
    >>> cam = Camera.look_down(width=64, height=64, fov_y_rad=np.deg2rad(45), height_m=0.5)
    >>> points_to_action(np.zeros((1, 2)), cam).round(6).tolist()
    [[0.0, 0.0]]
    """
    f = np.asarray(points, dtype=np.float64)
    if f.ndim != 2 or f.shape[1] != 2 or not np.all(np.isfinite(f)):
        raise ValueError(f"points must be a finite (n, 2) array of metres, got shape {f.shape}")
    _check_camera(camera)
    u, v, z = camera.project(np.column_stack([f, np.full(len(f), camera.table_height_m)]))
    if not np.all(z > 0):
        bad = int(np.flatnonzero(~(z > 0))[0])
        raise ValueError(
            f"point {bad} ({f[bad, 0]:.3g}, {f[bad, 1]:.3g}) m is not in front of the camera "
            f"(camera depth {z[bad]:.3g} m): it has no place in the image"
        )
    return np.column_stack([2.0 * u / camera.width - 1.0, 1.0 - 2.0 * v / camera.height])


def height_above_table(depth, camera: Camera, *, missing: float = np.nan) -> np.ndarray:
    """Height above the table plane (metres, float64 ``(H, W)``) of the point each pixel sees.

    Parameters
    ----------
    depth : (H, W) array
        Camera z-depth in metres, ``(H, W) == (camera.height, camera.width)``. NaN, inf, 0 and
        negative values are missing readings.
    camera : Camera
        The camera that took it.
    missing : float
        The value of missing readings: NaN (the default) says "no reading"; the env's uint8
        observation uses 0.0, the table's height.
    """
    d = np.asarray(depth, dtype=np.float64)
    if d.shape != (camera.height, camera.width):
        raise ValueError(
            f"depth shape {d.shape} does not match the camera's image size "
            f"({camera.height}, {camera.width})"
        )
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(d) & (d > 0)
    dz = camera.pixel_rays_world()[..., 2]
    h = camera.position[2] + np.where(ok, d, np.nan) * dz - camera.table_height_m
    return np.where(ok, h, missing)
