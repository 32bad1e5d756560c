"""Conversions between the env's action, image and world frames, done from ``info`` alone.

An agent sees only the observation and the ``info`` dict of ``reset``. ``info["camera"]`` is
the episode's :class:`analytic.Camera` (as a dict), which is all that is needed to turn finger
positions on the table (world frame, metres) into the env's action and back, and to turn the
default uint8 observation (height above the table, linear over ``height_range_m``) back into
the z-depth (metres) that :mod:`analytic.perception` reads.

The action convention is the env's (see :mod:`cage_env.env`): a pair ``(x, y)`` in [-1, 1] is
the pixel ``u = (x + 1) / 2 * W``, ``v = (1 - y) / 2 * H``, and the finger goes where that
pixel's ray meets the table. :func:`action_to_world` and :func:`world_to_action` are
:mod:`analytic.frames`'s (the env uses them too), re-exported here; for batches see
:func:`analytic.frames.actions_to_world`.

>>> import numpy as np
>>> from analytic import Camera
>>> cam = Camera.look_down(width=64, height=64, fov_y_rad=np.deg2rad(45), height_m=0.5)
>>> fingers = np.array([[0.0, 0.0], [0.05, 0.0], [0.0, 0.05]])  # (3, 2) world, metres
>>> a = world_to_action(fingers, cam)
>>> a.shape, a.dtype, bool(np.allclose(action_to_world(a, cam), fingers, atol=1e-7))
((6,), dtype('float32'), True)
>>> h = np.zeros((64, 64, 1), np.uint8)  # empty table
>>> d = height_uint8_to_depth(h, cam)
>>> bool(np.allclose(d, cam.depth_of_table(*cam.pixel_centres())))
True
"""

from __future__ import annotations

import numpy as np

from analytic import Camera
from analytic.checks import is_finite_real
from analytic.frames import action_to_world, world_to_action
from cage_env.defaults import DEFAULT_HEIGHT_RANGE_M
from cage_env.scene import CAM_FAR_M

__all__ = [
    "DEFAULT_HEIGHT_RANGE_M",
    "action_to_world",
    "camera_from_info",
    "check_height_range",
    "check_view",
    "depth_metres",
    "height_uint8_to_depth",
    "observation_depth",
    "observation_uint8",
    "one_image",
    "with_camera",
    "world_to_action",
]


def camera_from_info(info: dict) -> Camera:
    """The episode's camera from a ``reset``/``step`` info dict (``info["camera"]``)."""
    if not isinstance(info, dict) or "camera" not in info:
        raise ValueError("info must be the env's info dict, with a 'camera' entry")
    cam = info["camera"]
    return cam if isinstance(cam, Camera) else Camera.from_dict(cam)


def check_height_range(height_range_m) -> tuple[float, float]:
    """``(lo, hi)`` metres, the uint8 encoding's height range, if it is two finite numbers
    with ``lo < hi``; else ValueError.

    >>> check_height_range((0.1, 0.0))
    Traceback (most recent call last):
    ...
    ValueError: height_range_m must be two finite numbers lo < hi (metres), got (0.1, 0.0)
    """
    pair = tuple(height_range_m) if isinstance(height_range_m, (tuple, list, np.ndarray)) else ()
    if not (len(pair) == 2 and all(map(is_finite_real, pair)) and pair[0] < pair[1]):
        raise ValueError(
            f"height_range_m must be two finite numbers lo < hi (metres), got {height_range_m!r}"
        )
    return float(pair[0]), float(pair[1])


def one_image(array: np.ndarray) -> np.ndarray | None:
    """The ``(H, W)`` view of ``array`` (a numpy array) when it is one image, ``(H, W)`` or
    ``(H, W, 1)``; ``None`` for any other shape (a batch, channels first, several channels),
    which the caller refuses with its own message. The one home of that shape test.

    >>> one_image(np.zeros((6, 8, 1))).shape, one_image(np.zeros((6, 8))).shape
    ((6, 8), (6, 8))
    >>> one_image(np.zeros((1, 6, 8))), one_image(np.zeros((6, 8, 3))), one_image(np.zeros(8))
    (None, None, None)
    """
    if array.ndim == 2:
        return array
    if array.ndim == 3 and array.shape[-1] == 1:
        return array[..., 0]
    return None


def check_view(observation, info: dict) -> Camera:
    """The episode's camera (:func:`camera_from_info`), once the ``observation`` is known to
    be one image of it: ``(H, W)`` or ``(H, W, 1)`` at the camera's size, the env's uint8
    heights or its float depth in metres (:func:`depth_metres`). A ``ValueError`` otherwise:
    a caller's error, which an agent must not take for an empty scene.

    >>> from analytic import Camera
    >>> info = {"camera": Camera.look_down(width=8, height=6)}
    >>> check_view(np.zeros((6, 8, 1), np.uint8), info).width
    8
    >>> check_view(np.zeros((1, 6, 8, 1), np.uint8), info)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: observation must be one (H, W) or (H, W, 1) image ..., got shape (1, 6, 8, 1)
    """
    cam = camera_from_info(info)
    a = np.asarray(observation)
    view = one_image(a)
    if view is None or view.shape != (cam.height, cam.width):
        raise ValueError(
            "observation must be one (H, W) or (H, W, 1) image of the info's camera, "
            f"({cam.height}, {cam.width}), got shape {a.shape}"
        )
    if a.dtype != np.uint8 and a.dtype.kind != "f":
        raise ValueError(
            "observation must be the env's uint8 heights or its float depth in metres, got "
            f"dtype {a.dtype}"
        )
    if a.dtype.kind == "f":
        depth_metres(view)  # within the depth camera's range
    return cam


def with_camera(info: dict) -> dict:
    """``info`` with its camera as a :class:`~analytic.camera.Camera` (a shallow copy when the
    env gave a dict), so that an agent builds and checks the camera once per decision however
    many of its steps read it.

    >>> from analytic import Camera
    >>> cam = Camera.look_down(width=8, height=8)
    >>> info = with_camera({"camera": cam.as_dict()})
    >>> isinstance(info["camera"], Camera), with_camera(info) is info
    (True, True)
    """
    cam = camera_from_info(info)
    return info if info["camera"] is cam else {**info, "camera": cam}


def height_uint8_to_depth(obs, camera: Camera, height_range_m=DEFAULT_HEIGHT_RANGE_M) -> np.ndarray:
    """z-depth ``(H, W)`` float64 (metres) of a uint8 height observation ``(H, W)`` or
    ``(H, W, 1)``: the inverse of the env's encoding, up to its 0.5 mm quantisation.

    Missing readings were encoded as 0, like the table, so they come back as table depth.
    """
    h8 = one_image(np.asarray(obs))
    if h8 is None or h8.shape != (camera.height, camera.width):
        raise ValueError(
            f"observation shape {np.shape(obs)} does not match the camera "
            f"({camera.height}, {camera.width})"
        )
    lo, hi = (float(x) for x in height_range_m)
    h = lo + h8.astype(np.float64) * ((hi - lo) / 255.0)
    above = camera.position[2] - camera.table_height_m
    return (h - above) / camera.pixel_rays_world()[..., 2]


def depth_metres(obs) -> np.ndarray:
    """The env's float depth observation, ``(H, W)`` or ``(H, W, 1)`` metres, as ``(H, W)``
    float64. NaN, inf, 0 and negative readings stay as they are (perception reads them as
    missing). A finite reading past the depth camera's far clipping plane
    (:data:`cage_env.scene.CAM_FAR_M`, 5 m; the env clips its depth there, its observation
    space ends there) is a ``ValueError``: such an image is not the env's depth. The uint8
    height image cast to float is one; read as metres, its object would stand 60 m under the
    table, and the agents would have taken it for an empty scene.

    >>> depth_metres(np.full((2, 3, 1), 0.5, np.float32)).shape
    (2, 3)
    >>> depth_metres(np.full((2, 3), 60.0))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: a depth observation must be metres in [0, 5] (the depth camera's range), got ...
    """
    a = np.asarray(obs)
    d = one_image(a)
    if d is None:
        raise ValueError(f"observation must be (H, W) or (H, W, 1), got shape {a.shape}")
    d = np.asarray(d, dtype=np.float64)
    far = float(np.max(d, where=np.isfinite(d), initial=-np.inf))
    if far > CAM_FAR_M:
        raise ValueError(
            f"a depth observation must be metres in [0, {CAM_FAR_M:g}] (the depth camera's "
            f"range), got values up to {far:g}; a uint8 height observation must keep its "
            "uint8 dtype"
        )
    return d


def observation_depth(obs, info: dict, height_range_m=DEFAULT_HEIGHT_RANGE_M) -> np.ndarray:
    """z-depth ``(H, W)`` (metres) of an observation of either ``obs_mode``: a float
    observation is already depth in metres (:func:`depth_metres`), a uint8 one is decoded
    with the info's camera."""
    a = np.asarray(obs)
    cam = camera_from_info(info)
    if a.dtype == np.uint8:
        return height_uint8_to_depth(a, cam, height_range_m)
    return depth_metres(a)


def observation_uint8(obs, info: dict, height_range_m=DEFAULT_HEIGHT_RANGE_M) -> np.ndarray:
    """The default uint8 height observation ``(H, W)`` of an observation of either
    ``obs_mode``: a uint8 one as it is, a depth one (metres) encoded exactly as the env
    encodes it (:func:`cage_env.sensor.encode_height_uint8` of the height above the table,
    missing readings as the table), so that a model trained on the default observation can
    read a ``depth_m`` view of the same episode.

    >>> from analytic import Camera
    >>> cam = Camera.look_down(width=8, height=8, fov_y_rad=np.deg2rad(45), height_m=0.5)
    >>> d = cam.depth_of_table(*cam.pixel_centres())  # empty table
    >>> observation_uint8(d[..., None], {"camera": cam}).max()
    np.uint8(0)
    """
    from analytic.frames import height_above_table
    from cage_env.sensor import encode_height_uint8

    a = one_image(np.asarray(obs))
    if a is None:
        raise ValueError(f"observation must be (H, W) or (H, W, 1), got shape {np.shape(obs)}")
    if a.dtype == np.uint8:
        return a
    h = height_above_table(depth_metres(a), camera_from_info(info), missing=0.0)
    return encode_height_uint8(h, tuple(float(x) for x in height_range_m))
