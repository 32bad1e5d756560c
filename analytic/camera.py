"""A pinhole depth camera looking at a table: intrinsics, pose, projection and back-projection.

Frames
------
- World (table) frame: z up, the table top is the plane ``z = table_height_m``; metres.
- Camera frame: OpenCV convention, x right, y down, z forward along the optical axis; metres.
  ``world = rotation @ cam + position``.
- Pixels: ``u`` is the column, ``v`` the row, both measured from the top-left corner of the
  image, with pixel ``(u, v)`` covering ``[u, u + 1) x [v, v + 1)`` (so its centre is at
  ``u + 0.5``).
- Depth: the z coordinate in the camera frame (distance along the optical axis), in metres,
  which is what MuJoCo's depth buffer gives once linearised. Not the Euclidean range.

Example
-------
>>> import numpy as np
>>> cam = Camera.look_down(width=64, height=64, fov_y_rad=np.deg2rad(45), height_m=0.5)
>>> round(float(cam.depth_of_table(32, 32)), 6)  # the image centre sees the table 0.5 m away
0.5
>>> xyz = cam.backproject(np.array([32.0]), np.array([32.0]), np.array([0.5]))
>>> np.allclose(xyz, [[0.0, 0.0, 0.0]])
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .checks import check_count, is_finite_real

__all__ = ["Camera"]


def _rotation_x(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rotation_y(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@dataclass(frozen=True, eq=False)
class Camera:
    """Pinhole depth camera with its pose in the world.

    Attributes
    ----------
    width, height : int
        Image size in pixels (columns, rows).
    fx, fy, cx, cy : float
        Intrinsics in pixels. ``cx, cy`` are measured in the continuous pixel frame (the image
        centre of a 64-wide image is ``cx = 32``).
    rotation : (3, 3) array
        Camera-to-world rotation, OpenCV camera axes (x right, y down, z forward) as columns.
    position : (3,) array
        Camera centre in the world frame, metres.
    table_height_m : float
        Height of the table plane in the world frame, metres.

    Raises
    ------
    ValueError
        For sizes that are not whole numbers >= 1, intrinsics or a table height that are not
        finite numbers, non-positive focal lengths, a rotation that is not a proper rotation
        or a position that is not three finite numbers, and a camera that does not look at
        the table: its centre must be above the table plane and the ray through the image's
        centre must meet the table in front of it (a camera looking up or sideways, or a
        rotation in OpenGL's axes, made perception see objects that are not there).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    rotation: np.ndarray = field(repr=False)
    position: np.ndarray
    table_height_m: float = 0.0

    def __post_init__(self) -> None:
        for name in ("width", "height"):  # a fractional size would be truncated silently
            check_count(f"camera {name} (pixels)", getattr(self, name), 1)
        for name in ("fx", "fy", "cx", "cy", "table_height_m"):
            value = getattr(self, name)
            if not is_finite_real(value):
                raise ValueError(f"camera {name} must be a finite number, got {value!r}")
        if self.fx <= 0 or self.fy <= 0:
            raise ValueError(f"focal lengths must be positive, got fx={self.fx}, fy={self.fy}")
        try:  # a ragged list or text is numpy's conversion error otherwise
            rot = np.array(self.rotation, dtype=float)
            pos = np.array(self.position, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                "rotation must be a finite (3, 3) array and position a finite (3,) array of "
                f"numbers, got {self.rotation!r} and {self.position!r}"
            ) from None
        if rot.shape != (3, 3) or not np.all(np.isfinite(rot)):
            raise ValueError(f"rotation must be a finite (3, 3) array, got shape {rot.shape}")
        if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-6) or np.linalg.det(rot) < 0:
            raise ValueError("rotation must be a proper rotation matrix (orthonormal, det +1)")
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ValueError(f"position must be a finite (3,) array, got shape {pos.shape}")
        if not pos[2] > self.table_height_m:
            raise ValueError(
                f"the camera must be above the table: position z = {pos[2]:g} m, table at "
                f"{self.table_height_m:g} m"
            )
        # the ray through the image's centre must meet the table in front of the camera
        # (pixels past the horizon of a wide or steeply tilted camera just see no table)
        centre = [(self.width / 2 - self.cx) / self.fx, (self.height / 2 - self.cy) / self.fy, 1]
        down = float((rot @ np.array(centre))[2])
        if not down < -1e-9:  # a level ray meets the table at infinity (cos(pi / 2) is 6e-17)
            raise ValueError(
                "the camera must look down at the table: the ray through its image's centre "
                f"points {'up' if down > 0 else 'level'} (world z {down:.3g} per metre of "
                "depth); the rotation's columns are the OpenCV axes x right, y down, z forward "
                "(not OpenGL's, whose camera looks along -z)"
            )
        rot.setflags(write=False)
        pos.setflags(write=False)
        object.__setattr__(self, "rotation", rot)
        object.__setattr__(self, "position", pos)
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))

    # ------------------------------------------------------------------ constructors
    @classmethod
    def look_down(
        cls,
        *,
        width: int = 64,
        height: int = 64,
        fov_y_rad: float = np.deg2rad(45.0),
        height_m: float = 0.5,
        target_xy: tuple[float, float] = (0.0, 0.0),
        tilt_x_rad: float = 0.0,
        tilt_y_rad: float = 0.0,
        table_height_m: float = 0.0,
    ) -> Camera:
        """A camera ``height_m`` above the table looking straight down at ``target_xy``.

        The image's up direction is world +y and its right is world +x when untilted. A tilt
        rotates the camera about its own x and y axes (the hand-held Kinect of the paper) while
        keeping the camera centre fixed.
        """
        for name, value in (
            ("fov_y_rad", fov_y_rad),
            ("height_m", height_m),
            ("tilt_x_rad", tilt_x_rad),
            ("tilt_y_rad", tilt_y_rad),
            ("table_height_m", table_height_m),
        ):  # True was 1 m or 1 rad, text a TypeError from numpy
            if not is_finite_real(value):
                raise ValueError(f"{name} must be a finite number, got {value!r}")
        if not (0 < fov_y_rad < np.pi):
            raise ValueError(f"fov_y_rad must be in (0, pi), got {fov_y_rad}")
        if not height_m > 0:
            raise ValueError(f"height_m must be positive, got {height_m}")
        target = tuple(target_xy) if isinstance(target_xy, (tuple, list, np.ndarray)) else ()
        if not (len(target) == 2 and all(map(is_finite_real, target))):
            raise ValueError(f"target_xy must be two finite numbers (metres), got {target_xy!r}")
        f = 0.5 * height / np.tan(0.5 * fov_y_rad)
        # OpenCV axes for a downward camera: x -> world +x, y (down in image) -> world -y,
        # z (forward) -> world -z.
        base = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
        rot = base @ _rotation_x(tilt_x_rad) @ _rotation_y(tilt_y_rad)
        pos = np.array([target[0], target[1], table_height_m + height_m], dtype=float)
        return cls(width, height, f, f, width / 2.0, height / 2.0, rot, pos, table_height_m)

    # ------------------------------------------------------------------ geometry
    def rays(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Directions in the camera frame with unit z, for continuous pixel coordinates.

        ``u, v``: arrays of the same shape, pixel coordinates (use ``col + 0.5`` for centres).
        Returns ``(..., 3)``.
        """
        u = np.asarray(u, dtype=float)
        v = np.asarray(v, dtype=float)
        x = (u - self.cx) / self.fx
        y = (v - self.cy) / self.fy
        return np.stack([x, y, np.ones_like(x)], axis=-1)

    def rays_world(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """World-frame directions ``(..., 3)`` of the rays of pixels ``(u, v)``, scaled to unit
        camera z: a point seen at z-depth ``d`` is ``position + d * rays_world(u, v)``."""
        return self.rays(u, v) @ self.rotation.T

    def pixel_rays_world(self) -> np.ndarray:
        """``(height, width, 3)``: :meth:`rays_world` of every pixel centre. Its ``[..., 2]`` is
        the world z of each pixel's ray (negative for a camera looking down), which turns a
        z-depth into a height (:func:`analytic.frames.height_above_table`)."""
        return self.rays_world(*self.pixel_centres())

    def backproject(self, u: np.ndarray, v: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """World points ``(..., 3)`` in metres of pixels ``(u, v)`` seen at z-depth ``depth``."""
        cam = self.rays(u, v) * np.asarray(depth, dtype=float)[..., None]
        return cam @ self.rotation.T + self.position

    def backproject_to_table(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Where the rays of pixels ``(u, v)`` meet the table plane: ``(..., 2)`` world x, y."""
        return self.intersect_plane(u, v, self.table_height_m)[..., :2]

    def intersect_plane(self, u: np.ndarray, v: np.ndarray, z_world: float) -> np.ndarray:
        """Where the rays of pixels ``(u, v)`` meet the horizontal plane ``z = z_world``.

        Returns ``(..., 3)`` world points. Raises ``ValueError`` if a ray is parallel to the
        plane or meets it behind the camera.
        """
        d_world = self.rays_world(u, v)
        dz = d_world[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (z_world - self.position[2]) / dz
        if np.any(~np.isfinite(s)) or np.any(s <= 0):
            raise ValueError("some pixel rays do not meet the plane in front of the camera")
        return self.position + d_world * s[..., None]

    def depth_of_table(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Z-depth (metres) at which pixel ``(u, v)`` sees the table plane (nan: never)."""
        d_world = self.rays_world(u, v)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (self.table_height_m - self.position[2]) / d_world[..., 2]
        return np.where(s > 0, s, np.nan)

    def project(self, points_world: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Project world points ``(..., 3)`` to continuous pixels: returns ``(u, v, depth)``."""
        p = np.asarray(points_world, dtype=float)
        cam = (p - self.position) @ self.rotation
        z = cam[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = self.fx * cam[..., 0] / z + self.cx
            v = self.fy * cam[..., 1] / z + self.cy
        return u, v, z

    def pixel_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """``(u, v)`` arrays of shape ``(height, width)``: the centres of every pixel."""
        v, u = np.mgrid[0 : self.height, 0 : self.width]
        return u + 0.5, v + 0.5

    def image_corners(self) -> tuple[np.ndarray, np.ndarray]:
        """``(u, v)`` arrays of shape ``(4,)``: the image's four corners (pixels), going round.

        >>> Camera.look_down(width=4, height=2).image_corners()[0].tolist()
        [0.0, 4.0, 4.0, 0.0]
        """
        return np.array([0.0, self.width, self.width, 0.0]), np.array(
            [0.0, 0.0, self.height, self.height]
        )

    def farthest_table_depth(self) -> float:
        """The largest z-depth (metres) at which a pixel of the image sees the table, or +inf
        when a corner ray of the image does not meet it (the top rows see past the horizon).

        The inverse depth of a plane is affine in ``(u, v)``, so over the image rectangle the
        depth is largest at a corner: the four corner rays bound every pixel's.

        >>> Camera.look_down(height_m=0.5).farthest_table_depth()  # straight down: 0.5 everywhere
        0.5
        >>> Camera.look_down(tilt_x_rad=np.deg2rad(80)).farthest_table_depth()  # past the horizon
        inf
        """
        depth = self.depth_of_table(*self.image_corners())
        return float(depth.max()) if np.all(depth > 0) else math.inf

    def table_footprint(self) -> np.ndarray:
        """``(4, 2)`` world x, y of the image corners projected onto the table (CCW not implied)."""
        return self.backproject_to_table(*self.image_corners())

    def as_dict(self) -> dict:
        """Plain-Python description (lists and floats), for ``info`` dicts and JSON."""
        return {
            "width": self.width,
            "height": self.height,
            "fx": float(self.fx),
            "fy": float(self.fy),
            "cx": float(self.cx),
            "cy": float(self.cy),
            "rotation": self.rotation.tolist(),
            "position": self.position.tolist(),
            "table_height_m": float(self.table_height_m),
        }

    @classmethod
    def from_dict(cls, d: dict) -> Camera:
        """Inverse of :meth:`as_dict`; a ``ValueError`` naming a missing entry."""
        if not isinstance(d, dict):
            raise ValueError(
                f"a camera dict must be a dict (Camera.as_dict), got {type(d).__name__}"
            )
        missing = [
            k
            for k in ("width", "height", "fx", "fy", "cx", "cy", "rotation", "position")
            if k not in d
        ]
        if missing:
            raise ValueError(f"a camera dict needs {missing} (Camera.as_dict writes them)")
        return cls(
            d["width"],
            d["height"],
            d["fx"],
            d["fy"],
            d["cx"],
            d["cy"],
            np.asarray(d["rotation"]),
            np.asarray(d["position"]),
            d.get("table_height_m", 0.0),
        )
