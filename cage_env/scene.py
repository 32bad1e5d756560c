"""The MuJoCo scene: table, target prism, distractors, three fingers and two cameras.

The model is compiled once per environment, and the renderer (a GL context) is created once,
lazily, on the first render. Objects change per episode without recompiling, in two ways:

- **Static meshes.** Every object known in advance (the env's catalogue of train or test
  shapes, the paper's six objects, the named reference shapes) is compiled into the model as its
  own prism mesh, hidden in geom group 5. An episode shows one of them by moving it to the
  object's pose (``geom_pos``, ``geom_quat``) and putting it in group 0. No GPU upload: the
  render costs the same as for a fixed scene (about 0.2 ms at 64 x 64 here).
- **Dynamic meshes.** Other objects (fresh random shapes, custom polygons) and the distractors
  are written into meshes with a fixed vertex budget (a ring of ``RING`` boundary points: the
  polygon's vertices plus extra points on its edges, so the outline is exact) by rewriting
  ``model.mesh_vert`` and re-sending the mesh with ``mjr_uploadMesh``, which costs about
  0.15-0.4 ms of render time with Mesa. Recompiling the model instead costs about 2 ms, plus a
  new GL context (50 ms or more), because a render context is tied to its model.

A prism over an ``n``-gon is ``2n`` vertices (top ring, bottom ring) and ``4n - 4`` triangles,
with vertices written in the object frame (MuJoCo's re-centring of meshes is undone after
compiling). Meshes are visual only (``contype = conaffinity = 0``).

Frames: world z up, the table top is ``z = 0``; every position in metres.

>>> import numpy as np
>>> from analytic import Camera
>>> scene = CageScene(obs_size=(32, 32))
>>> cam = Camera.look_down(width=32, height=32, fov_y_rad=np.deg2rad(45), height_m=0.5)
>>> scene.set_camera(cam)
>>> scene.set_target(np.array([[-0.05, -0.05], [0.05, -0.05], [0.0, 0.05]]), height_m=0.04)
>>> depth = scene.render_depth()
>>> depth.shape, round(float(depth[16, 16]), 3)  # the camera sees the prism's top at 0.46 m
((32, 32), 0.46)
>>> scene.close()
"""

from __future__ import annotations

import mujoco
import numpy as np

from analytic.checks import is_integer
from analytic.geometry import resample_boundary

from .rendering import MAX_IMAGE_SIDE, GLRenderer

__all__ = ["RING", "CageScene", "box_downsample", "resample_ring"]

RING = 64  # boundary points of the dynamic target mesh (the most vertices an object may have)
DISTRACTOR_RING = 32
FINGER_LENGTH_M = 0.12  # (metres) visible length of a finger cylinder, from the table up
_PARKED = np.array([100.0, 0.0, 0.0])  # (metres) far outside every view
_HIDDEN_GROUP = 5  # geom group not rendered
CAM_NEAR_M, CAM_FAR_M = 0.01, 5.0  # (metres) clipping planes (the model extent is 1 m)


def resample_ring(poly: np.ndarray, n: int, return_mask: bool = False):
    """``(n, 2)`` points on the outline of ``poly`` (``(N, 2)``, ``N <= n``) that keep every
    vertex, in order, and spread ``n - N`` extra points over the edges in proportion to their
    lengths (:func:`analytic.geometry.resample_boundary`, ``rule="extra"``). With
    ``return_mask``, also the ``(n,)`` bool mask of the original vertices.

    >>> ring, mask = resample_ring(np.array([[0., 0.], [1., 0.], [0., 1.]]), 6, return_mask=True)
    >>> ring[mask].tolist(), int(mask.sum())
    ([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], 3)
    """
    poly = np.asarray(poly, dtype=float)
    m = len(poly)
    if m > n:
        raise ValueError(f"the scene renders polygons of at most {n} vertices, got {m}")
    if m == n:
        return (poly, np.ones(n, dtype=bool)) if return_mask else poly
    return resample_boundary(poly, n, rule="extra", return_mask=return_mask)


def box_downsample(image: np.ndarray, k: int) -> np.ndarray:
    """Mean of each ``k x k`` block of an ``(k H, k W)`` image: ``(H, W)`` float32.

    Sums in float64, so a block of equal values comes back unchanged.

    >>> box_downsample(np.arange(16, dtype=np.float32).reshape(4, 4), 2).tolist()
    [[2.5, 4.5], [10.5, 12.5]]
    """
    a = np.asarray(image)
    if a.ndim != 2 or a.shape[0] % k or a.shape[1] % k:
        raise ValueError(f"image shape {a.shape} is not a 2-D multiple of k={k}")
    h, w = a.shape[0] // k, a.shape[1] // k
    return a.reshape(h, k, w, k).mean(axis=(1, 3), dtype=np.float64).astype(np.float32)


def _prism_faces(n: int) -> np.ndarray:
    i = np.arange(1, n - 1)
    top = np.stack([np.zeros_like(i), i, i + 1], axis=1)
    bottom = np.stack([np.full_like(i, n), n + i + 1, n + i], axis=1)
    k = np.arange(n)
    j = (k + 1) % n
    sides = np.stack([np.stack([n + k, n + j, j], 1), np.stack([n + k, j, k], 1)], 1)
    return np.concatenate([top, bottom, sides.reshape(-1, 3)]).astype(np.int32)


def _prism_vertices(ring: np.ndarray, height_m: float) -> np.ndarray:
    """``(2n, 3)`` vertices (top ring then bottom ring) of a prism over a CCW ``(n, 2)`` ring."""
    n = len(ring)
    v = np.empty((2 * n, 3))
    v[:n, :2] = ring
    v[n:, :2] = ring
    v[:n, 2] = height_m
    v[n:, 2] = 0.0
    return v


def _prism_normals(n: int) -> np.ndarray:
    """Per-vertex normals: straight up on the top ring, down on the bottom ring."""
    nrm = np.zeros((2 * n, 3))
    nrm[:n, 2] = 1.0
    nrm[n:, 2] = -1.0
    return nrm


def _mesh_xml(name: str, ring: np.ndarray, height_m: float) -> str:
    verts = _prism_vertices(ring, height_m)
    # Distinct vertices, so that the compiler keeps all 2n of them in order.
    verts = verts + 1e-7 * np.arange(len(verts))[:, None] / len(verts)
    v = " ".join(f"{x:.9g}" for x in verts.ravel())
    f = " ".join(str(i) for i in _prism_faces(len(ring)).ravel())
    return f'<mesh name="{name}" vertex="{v}" face="{f}"/>'


def _circle(n: int) -> np.ndarray:
    t = 2 * np.pi * np.arange(n) / n
    return 0.05 * np.column_stack([np.cos(t), np.sin(t)])


def _image_size(name: str, size) -> tuple[int, int]:
    """``(width, height)`` as two ints from 1 to ``MAX_IMAGE_SIDE``, or a ``ValueError``."""
    ok = (
        not isinstance(size, (str, bytes))
        and np.ndim(size) == 1
        and len(size) == 2
        and all(is_integer(v) and 1 <= v <= MAX_IMAGE_SIDE for v in size)
    )
    if not ok:
        raise ValueError(
            f"{name} must be (width, height), two ints from 1 to {MAX_IMAGE_SIDE} "
            f"pixels (the off-screen GL buffer's limit), got {size!r}"
        )
    return int(size[0]), int(size[1])


class CageScene:
    """The compiled model, its data and a lazily created renderer.

    Parameters
    ----------
    finger_radius_m : float
        Radius of the three vertical finger cylinders, metres (at least 1 mm is drawn).
    obs_size : (width, height)
        Pixels of the depth camera ``"depth"``.
    render_size : (width, height)
        Pixels of the colour camera ``"top"`` (orthographic, straight down).
    max_distractors : int
        Number of distractor meshes.
    static_prisms : sequence of (outline (N, 2), height_m)
        Objects compiled in as static meshes, outlines in their own frame (metres, CCW).
    depth_supersample : int
        ``k`` in 1..8 (default 1): :meth:`render_depth` renders ``k W x k H`` pixels with the
        same camera and returns the mean z-depth (metres) of each ``k x k`` block, an
        anti-aliased image in which a pixel on an outline mixes the depths it covers. 1 is
        one ray per pixel centre.
    """

    def __init__(
        self,
        *,
        finger_radius_m: float = 0.005,
        obs_size=(64, 64),
        render_size=(256, 256),
        max_distractors: int = 0,
        static_prisms=(),
        depth_supersample: int = 1,
    ) -> None:
        k = depth_supersample
        if not (is_integer(k) and 1 <= k <= 8):
            raise ValueError(
                f"depth_supersample must be an integer from 1 to 8 (1: no supersampling), got {k!r}"
            )
        self.depth_supersample = int(k)
        self.obs_size = _image_size("obs_size", obs_size)
        self.render_size = _image_size("render_size", render_size)
        self.max_distractors = int(max_distractors)
        self.finger_radius_m = float(finger_radius_m)
        off_w = max(self.depth_supersample * self.obs_size[0], self.render_size[0])
        off_h = max(self.depth_supersample * self.obs_size[1], self.render_size[1])
        if max(off_w, off_h) > MAX_IMAGE_SIDE:
            raise ValueError(
                f"the off-screen buffer, max(depth_supersample * obs_size, render_size) = "
                f"{off_w} x {off_h} pixels, exceeds {MAX_IMAGE_SIDE} per side; lower "
                f"depth_supersample ({self.depth_supersample}), obs_size {self.obs_size} or "
                f"render_size {self.render_size}"
            )
        # (name, outline, height, material): dynamic target, distractors, then static meshes.
        prisms = [("target", _circle(RING), 0.03, "target")]
        prisms += [
            (f"distractor{k}", _circle(DISTRACTOR_RING), 0.03, "distractor")
            for k in range(self.max_distractors)
        ]
        self._n_static = len(static_prisms)
        for k, (outline, height) in enumerate(static_prisms):
            outline = np.asarray(outline, dtype=float)
            if len(outline) > RING:
                raise ValueError(f"objects may have at most {RING} vertices, got {len(outline)}")
            prisms.append((f"static{k}", outline, float(height), "target"))
        meshes = "".join(_mesh_xml(name, ring, h) for name, ring, h, _ in prisms)
        geoms = "".join(
            f'<geom name="{name}" type="mesh" mesh="{name}" material="{mat}" '
            f'group="{_HIDDEN_GROUP}"/>'
            for name, _, _, mat in prisms
        )
        half = 0.5 * FINGER_LENGTH_M
        visual_r = max(self.finger_radius_m, 0.001)  # point fingers are drawn 1 mm thick
        fingers = "".join(
            f'<body name="finger{i}" mocap="true" pos="{100 + i} 0 0">'
            f'<geom name="finger{i}" type="cylinder" size="{visual_r} {half}" '
            f'pos="0 0 {half}" rgba="0.85 0.85 0.85 1"/></body>'
            for i in range(3)
        )
        xml = f"""
<mujoco model="three_finger_cage">
  <statistic extent="1" center="0 0 0"/>
  <visual>
    <map znear="{CAM_NEAR_M}" zfar="{CAM_FAR_M}"/>
    <global offwidth="{off_w}" offheight="{off_h}"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
  </visual>
  <default><geom contype="0" conaffinity="0"/></default>
  <asset>
    <material name="table" rgba="0.55 0.5 0.45 1" specular="0"/>
    <material name="target" rgba="0.2 0.45 0.85 1" specular="0.1"/>
    <material name="distractor" rgba="0.6 0.55 0.3 1" specular="0.1"/>
    {meshes}
  </asset>
  <worldbody>
    <light pos="0.3 -0.3 1.5" dir="-0.2 0.2 -1" diffuse="0.35 0.35 0.35" specular="0 0 0"
           castshadow="false"/>
    <geom name="table" type="box" size="1 1 0.01" pos="0 0 -0.01" material="table"/>
    {geoms}
    {fingers}
    <camera name="depth" pos="0 0 0.5" fovy="45"/>
    <camera name="top" pos="0 0 0.5" projection="orthographic" fovy="0.4"/>
  </worldbody>
</mujoco>"""
        self.model = m = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(m)
        self._mesh_ids, self._geom_ids = [], []
        for name, ring, h, _ in prisms:
            mid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_MESH, name)
            gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
            n = len(ring)
            fa = m.mesh_faceadr[mid]
            faces = m.mesh_face[fa : fa + m.mesh_facenum[mid]]
            if (
                m.mesh_vertnum[mid] != 2 * n
                or m.mesh_normalnum[mid] != 2 * n
                or not np.array_equal(faces, _prism_faces(n))
                or not np.array_equal(m.mesh_facenormal[fa : fa + len(faces)], faces)
            ):
                raise RuntimeError(
                    f"MuJoCo changed the layout of prism mesh {name!r} when "
                    "compiling; cage_env cannot rewrite it in place"
                )
            # Undo MuJoCo's re-centring: vertices in the object frame, geom frame = pose.
            va, na = m.mesh_vertadr[mid], m.mesh_normaladr[mid]
            m.mesh_vert[va : va + 2 * n] = _prism_vertices(ring, h)
            m.mesh_normal[na : na + 2 * n] = _prism_normals(n)
            m.geom_pos[gid] = _PARKED
            m.geom_quat[gid] = [1.0, 0.0, 0.0, 0.0]
            self._mesh_ids.append(mid)
            self._geom_ids.append(gid)
        self._static0 = 1 + self.max_distractors
        self._shown = 0  # index (into _geom_ids) of the geom now showing the target
        self.cam_ids = {
            c: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, c) for c in ("depth", "top")
        }
        self.finger_geom_ids = [
            mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"finger{i}") for i in range(3)
        ]
        self.renderer = GLRenderer(m)
        self._dirty = True

    # ------------------------------------------------------------------ scene edits
    def _place(self, k: int, pose) -> None:
        gid = self._geom_ids[k]
        x, y, th = pose
        self.model.geom_pos[gid] = (x, y, 0.0)
        self.model.geom_quat[gid] = (np.cos(0.5 * th), 0.0, 0.0, np.sin(0.5 * th))
        self.model.geom_group[gid] = 0

    def _hide(self, k: int) -> None:
        gid = self._geom_ids[k]
        self.model.geom_group[gid] = _HIDDEN_GROUP
        self.model.geom_pos[gid] = _PARKED

    def _write_dynamic(self, k: int, outline: np.ndarray, height_m: float) -> None:
        m, mid = self.model, self._mesh_ids[k]
        n = RING if k == 0 else DISTRACTOR_RING
        a = m.mesh_vertadr[mid]
        m.mesh_vert[a : a + 2 * n] = _prism_vertices(resample_ring(outline, n), height_m)
        self.renderer.upload_mesh(mid)

    def set_target(
        self,
        outline: np.ndarray | None,
        height_m: float = 0.0,
        pose=(0.0, 0.0, 0.0),
        static_index: int | None = None,
    ) -> None:
        """Show the target prism at ``pose = (x_m, y_m, theta_rad)``: static mesh
        ``static_index``, or the dynamic mesh rewritten to ``outline (N <= 64, 2)`` (object
        frame, CCW, metres) and ``height_m``."""
        self._hide(self._shown)
        if static_index is None:
            self._write_dynamic(0, outline, height_m)
            self._shown = 0
        else:
            if not 0 <= static_index < self._n_static:
                raise ValueError(
                    f"static_index must be in [0, {self._n_static}), got {static_index}"
                )
            self._shown = self._static0 + static_index
        self._place(self._shown, pose)
        self._dirty = True

    def set_distractors(self, prisms) -> None:
        """``prisms``: a list of ``(outline_world (N <= 32, 2), height_m)``; unused distractor
        meshes are hidden."""
        if len(prisms) > self.max_distractors:
            raise ValueError(f"at most {self.max_distractors} distractors, got {len(prisms)}")
        for k in range(self.max_distractors):
            if k < len(prisms):
                self._write_dynamic(k + 1, *prisms[k])
                self._place(k + 1, (0.0, 0.0, 0.0))
            else:
                self._hide(k + 1)
        self._dirty = True

    def set_fingers(self, fingers: np.ndarray | None, rgba=None) -> None:
        """Finger cylinders at ``fingers (3, 2)`` world metres, or parked out of view (None)."""
        if fingers is None:
            self.data.mocap_pos[:] = _PARKED + np.arange(3)[:, None] * [1.0, 0.0, 0.0]
        else:
            self.data.mocap_pos[:, :2] = fingers
            self.data.mocap_pos[:, 2] = 0.0
        if rgba is not None:
            self.model.geom_rgba[self.finger_geom_ids] = rgba
        self._dirty = True

    def set_camera(self, camera, which: str = "depth") -> None:
        """Place MuJoCo camera ``which`` to match an :class:`analytic.Camera` exactly.

        The MuJoCo camera looks along its -z with y up, the OpenCV one along +z with y down:
        ``R_opencv = cam_xmat @ diag(1, -1, -1)``; ``fovy = 2 atan(H / 2 / fy)``. MuJoCo's
        pinhole has square pixels and a centred principal point, which is checked.
        """
        w, h = self.obs_size if which == "depth" else self.render_size
        if (camera.width, camera.height) != (w, h):
            raise ValueError(
                f"camera is {camera.width}x{camera.height}, the {which!r} view renders {w}x{h}"
            )
        tol = 1e-9 * max(w, h, camera.fy)
        if (
            abs(camera.fx - camera.fy) > tol
            or abs(camera.cx - 0.5 * w) > tol
            or abs(camera.cy - 0.5 * h) > tol
        ):
            raise ValueError(
                "MuJoCo cameras need fx == fy and the principal point at the image centre"
            )
        cid = self.cam_ids[which]
        xmat = camera.rotation * np.array([1.0, -1.0, -1.0])  # = R @ diag(1, -1, -1)
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, xmat.ravel())
        self.model.cam_pos[cid] = camera.position
        self.model.cam_quat[cid] = quat
        self.model.cam_fovy[cid] = np.rad2deg(2.0 * np.arctan(0.5 * h / camera.fy))
        self._dirty = True

    def set_top_view(self, centre_xy, extent_m: float, height_m: float = 0.5) -> None:
        """The colour camera ``"top"``: orthographic, straight down at ``centre_xy``, showing
        ``extent_m`` metres of table vertically (image up is world +y)."""
        cid = self.cam_ids["top"]
        self.model.cam_pos[cid] = [centre_xy[0], centre_xy[1], height_m]
        self.model.cam_quat[cid] = [1.0, 0.0, 0.0, 0.0]
        self.model.cam_fovy[cid] = extent_m
        self._dirty = True

    # ------------------------------------------------------------------ rendering
    def _update(self) -> None:
        if self._dirty:
            mujoco.mj_kinematics(self.model, self.data)
            mujoco.mj_camlight(self.model, self.data)
            self._dirty = False

    def render_depth(self) -> np.ndarray:
        """``(H, W)`` float32 z-depth (metres) from the ``"depth"`` camera, exact at the pixel
        centres, or with ``depth_supersample = k > 1`` the mean over ``k x k`` rays per pixel.

        MuJoCo's camera is set by its vertical field of view, so the ``k W x k H`` render has
        the same frustum and its ``k x k`` blocks tile the ``W x H`` pixels exactly.
        """
        self._update()
        k = self.depth_supersample
        w, h = self.obs_size
        if k == 1:
            return self.renderer.render_depth(self.data, self.cam_ids["depth"], w, h)
        fine = self.renderer.render_depth(self.data, self.cam_ids["depth"], k * w, k * h)
        return box_downsample(fine, k)

    def render_rgb(self) -> np.ndarray:
        """``(H, W, 3)`` uint8 colour image from the ``"top"`` camera."""
        self._update()
        return self.renderer.render_rgb(self.data, self.cam_ids["top"], *self.render_size)

    def close(self) -> None:
        self.renderer.release()
