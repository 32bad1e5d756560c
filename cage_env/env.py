"""``ThreeFingerCage-v0``: place three fingers around a convex object seen in a depth image.

One step per episode. ``reset`` puts a convex prism on the table, renders MuJoCo depth from a
(randomly tilted) camera above it and applies a Kinect-like noise model; ``step`` reads three
finger positions and scores them with :func:`analytic.evaluate` on the true object.

Spaces
------
- Observation, ``obs_mode="uint8"`` (default): ``Box(0, 255, (H, W, 1), uint8)``, the height
  above the table of what each pixel sees, linear over ``height_range_m`` (default 0 to
  12.75 cm, 0.5 mm per level), missing readings 0; see :mod:`cage_env.sensor`.
  ``obs_mode="depth_m"``: ``Box(0, 5, (H, W, 1), float32)``, noisy z-depth in metres (0 = no
  reading). The observation returned by ``step`` is the one returned by ``reset`` (a copy).
- Action: ``Box(-1, 1, (6,), float32)``, three ``(x, y)`` pairs. A pair is a point of the
  image, ``u = (x + 1) / 2 * W`` columns from the left and ``v = (1 - y) / 2 * H`` rows from the
  top (so +x is image right, +y image up, and for an untilted camera world +x, +y), and the
  finger goes where that pixel's ray meets the table. ``step`` also takes the pairs as a
  ``(3, 2)`` array (one row per finger), and either layout with axes of length 1 added
  (``(1, 6)``, ``(6, 1)``, ``(1, 3, 2)``); any other shape (``(2, 3)`` included: it would
  mix the fingers) and any dtype but an integer or floating one (bool,
  complex, strings, objects) raise ``ValueError``. Out-of-range values are clipped to
  [-1, 1] (``info["action_clipped"]`` says so); NaN or inf raise ``ValueError``.
  :meth:`ThreeFingerCageEnv.action_to_world` and :meth:`ThreeFingerCageEnv.world_to_action`
  convert, with the current episode's camera.

Episodes
--------
``reset(seed=..., options={"object": ..., "pose": ...})``: ``object`` is a name (see
:func:`cage_env.objects.valid_object_names`: a paper object, a reference shape, or a family
name, which draws a random member), a :class:`~cage_env.objects.ConvexObject`, or an ``(N, 2)``
array of points (their convex hull, at most 64 vertices); ``pose`` is ``(x_m, y_m, theta_rad)``
of the object's centroid and orientation. A pose whose centroid the nominal camera (the
constructor's camera, without the random hand-held tilt) does not see on the table, a given
object wider than that camera's view of the table (an outline in millimetres, say) and an
object whose top is not below the camera raise ``ValueError``. The reward: see
:mod:`cage_env.reward`.
``terminated`` is True and ``truncated`` False after the single step; stepping again raises.

info
----
After ``reset``: ``object_polygon`` (64, 2) world metres (the exact outline: its N vertices in
order plus 64 - N points on its edges, so that every info has the same shape and vector envs
can batch it), ``object_vertex_mask`` (64,) bool (``object_polygon[mask]`` is the (N, 2)
vertex polygon, also ``env.unwrapped.object_polygon``), ``object_name``, ``object_family``,
``object_height_m``, ``object_pose`` (3,), ``object_robustness`` (the object's achievable
robustness: how well the privileged robust planner's cage survives 1 mm finger error with this
env's fingers, see :mod:`cage_env.catalogue`), ``finger_radius_m``, ``height_range_m`` (the
uint8 encoding's range, metres) and ``camera`` (``Camera.as_dict()``: intrinsics in
pixels, OpenCV camera-to-world rotation, position in metres; also ``env.unwrapped.camera``).
After ``step``: ``object_polygon``, ``object_vertex_mask``, ``object_name``,
``object_robustness``, ``finger_radius_m``, ``fingers`` (3, 2)
world metres (after clipping), ``valid``, ``translational``, ``complete``, ``is_success``
(= ``complete``), ``margin`` (Exp. (5), signed metres), ``score``, ``penetration`` (metres),
``reason``, ``rotation_range`` (2,) radians (ccw, cw; inf where the cage never closes, 0 when
not a translational cage), ``action_clipped`` and the reward terms
``reward_success``, ``reward_margin``, ``reward_near_miss``, ``reward_penetration`` (which sum
to the reward); with ``reward_mode="oracle_ratio"`` also ``oracle_margin`` (metres, 0 when
the planner found no cage); with ``reward_mode="robust"`` also ``robust_success`` (in [0, 1]).
Infos never hold nan.

>>> import gymnasium as gym, numpy as np
>>> import cage_env
>>> env = gym.make("ThreeFingerCage-v0")
>>> obs, info = env.reset(seed=0, options={"object": "paper_box", "pose": (0.0, 0.0, 0.0)})
>>> obs.shape, obs.dtype, info["object_name"]
((64, 64, 1), dtype('uint8'), 'paper_box')
>>> fingers = np.array([[0.0, -0.2], [0.2, 0.15], [-0.2, 0.15]])  # far around the object
>>> obs, reward, terminated, truncated, info = env.step(env.unwrapped.world_to_action(fingers))
>>> terminated, truncated, info["valid"], info["is_success"], reward < 0
(True, False, True, False, True)
>>> env.close()
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from analytic import Camera
from analytic.checks import is_finite_real, is_integer
from analytic.frames import (
    action_to_world,
    height_above_table,
    is_action_layout,
    world_to_action,
)
from analytic.geometry import diameter

from .defaults import DEFAULT_FINGER_RADIUS_M, DEFAULT_HEIGHT_RANGE_M
from .distractors import sample_distractors
from .objects import (
    FAMILY_NAMES,
    ConvexObject,
    ObjectSampler,
    named_object,
    tallest_height_m,
    valid_object_names,
)
from .reward import REWARD_MODES, OracleMargins, reward_terms
from .scene import CAM_FAR_M, CAM_NEAR_M, MAX_IMAGE_SIDE, RING, CageScene, resample_ring
from .sensor import SensorConfig, apply_sensor_noise, encode_height_uint8

__all__ = ["ThreeFingerCageEnv"]

_OPTION_KEYS = ("object", "pose")
_VERDICT_RGBA = {  # finger and frame colours of the rgb render
    "complete": (0.1, 0.8, 0.2, 1.0),
    "translational": (1.0, 0.65, 0.0, 1.0),
    "open": (0.6, 0.6, 0.6, 1.0),
    "invalid": (0.9, 0.1, 0.1, 1.0),
    "none": (0.85, 0.85, 0.85, 1.0),
}


def _object_key(obj: ConvexObject) -> bytes:
    return obj.polygon.tobytes() + np.float64(obj.height_m).tobytes()


def _view_margin(camera: Camera, xy) -> float:
    """Signed distance (metres, positive inside) from the table point ``xy`` to the edge of
    ``camera``'s view of the table: the region whose points project into the image
    (``0 <= u <= width``, ``0 <= v <= height``) in front of the camera. That region is the
    intersection of four half-planes of the table (one per image edge), so the distance is
    exact; +inf when no edge bounds it."""
    r = camera.rotation  # camera to world: a world point p is (p - position) @ r in the camera
    g = np.array(
        [
            [camera.fx, 0.0, camera.cx],  # u >= 0
            [-camera.fx, 0.0, camera.width - camera.cx],  # u <= width
            [0.0, camera.fy, camera.cy],  # v >= 0
            [0.0, -camera.fy, camera.height - camera.cy],  # v <= height
        ]
    )
    m = g @ r.T  # rows: world normals of the four image-edge planes through the camera
    d = np.array([xy[0], xy[1], camera.table_height_m]) - camera.position
    value = m @ d  # >= 0 on the inner side of each plane (together they imply depth >= 0)
    norm = np.hypot(m[:, 0], m[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        dist = np.where(norm > 0, value / np.where(norm > 0, norm, 1.0), np.inf * np.sign(value))
    return float(np.nan_to_num(dist, nan=np.inf).min())


def _view_span(camera: Camera) -> float:
    """The diameter (metres) of ``camera``'s view of the table: the largest distance between
    two of the points where the image's corner rays meet it; +inf when a corner ray does not
    meet it (the image's top rows see past the horizon). No object wider than this is ever
    whole in the image.

    >>> cam = Camera.look_down(width=64, height=64, fov_y_rad=np.deg2rad(45), height_m=0.5)
    >>> round(_view_span(cam), 4)  # the diagonal of a 0.414 m square
    0.5858
    """
    if math.isinf(camera.farthest_table_depth()):
        return math.inf
    return diameter(camera.table_footprint())


class ThreeFingerCageEnv(gym.Env, EzPickle):
    """Three-finger caging of a planar convex object from one depth image.

    Copies and pickles (:class:`gymnasium.utils.EzPickle`) hold the constructor arguments only:
    ``pickle.loads(pickle.dumps(env))`` and ``copy.deepcopy(env)`` build a fresh env with the
    same arguments, not yet reset (no current object, camera or random state), so that the env
    can be sent to worker processes; reset it with a seed to repeat an episode.

    Parameters
    ----------
    object_set : str
        One of ``"train"``, ``"test"``, ``"hard"``, ``"paper"``, ``"wide"``, ``"edge"``,
        ``"beyond"``, ``"beyond_near"``, ``"beyond_far"``, ``"wide_proxy"``.
        See :mod:`cage_env.objects` (the sets after ``"paper"`` are for training and
        validating learned agents).
    object_pool_size : int or None
        Train/test sets as a fixed catalogue of this many shapes (default 1000, seeded by
        ``object_seed``), or ``None`` for a fresh random shape every episode (slower: the
        evaluator's per-shape set-up, about 2 ms, is then paid every episode).
    object_seed : int
        Seed of the catalogue (independent of the episode seeds).
    obs_mode : {"uint8", "depth_m"}
    width, height : int
        Observation size in pixels (default 64 x 64), each 1 to 4096; with
        ``depth_supersample`` ``k``, ``k * width`` and ``k * height`` must not exceed 4096 either
        (the off-screen GL buffer, :data:`cage_env.rendering.MAX_IMAGE_SIDE`).
    fov_y_rad : float
        Vertical field of view of the depth camera (default 45 degrees).
    camera_height_m : float
        Camera height above the table (default 0.5 m), looking down at ``camera_target_xy``.
        Its lowest position (less the sensor's ``height_jitter_m``) must be more than the
        near clipping distance (1 cm) above the tallest object of ``object_set``
        (:func:`cage_env.objects.tallest_height_m`: 8 cm, 6 cm for ``"paper"``).
    camera_tilt_rad : (float, float)
        Fixed tilt about the camera's own x and y axes (default 0), each a finite angle below
        30 degrees, to which the sensor model adds its random hand-held tilt; and
        ``camera_target_xy`` must stay in the tilted view (at the default 45 degree field of
        view, a tilt past its half angle, about 22 degrees, turns the view off it: a
        ``ValueError``).
    sensor_noise : {"kinect", "none"} or SensorConfig
        Kinect-like noise and hand-held tilt, or exact depth from an untilted camera.
    height_range_m : (float, float)
        Heights ``(lo, hi)`` mapped onto 0..255 in ``obs_mode="uint8"``. It must show both
        the table and every object of the set: ``lo <= 0`` and ``hi`` at least the tallest
        object height of ``object_set`` (:func:`cage_env.objects.tallest_height_m`), else
        ``ValueError``. (A custom object taller than ``hi`` reads 255 on its top.)
    finger_radius_m : float
        Radius of the disc fingers (default 5 mm); the evaluator dilates the object by it.
    reward_mode : {"score", "oracle_ratio", "robust"}
        See :mod:`cage_env.reward`. ``"robust"`` replaces the complete-cage bonus by
        ``success_bonus`` times the placement's robust success: the fraction of
        ``robust_samples`` finger errors of ``robust_sigma_m`` (drawn once per episode, at
        ``reset``) under which it stays a complete cage on the true object.
    success_bonus : float
        Reward added for a complete cage (default 1): a finite number, not a bool.
    robust_sigma_m : float
        ``reward_mode="robust"``: finger error per axis, metres (default 1 mm).
    robust_samples : int
        ``reward_mode="robust"``: error draws per episode (default 64; one batched evaluator
        call, about 0.2-2 ms).
    max_distractors : int
        Distractor prisms touching or overlapping the target (default 0); each is present
        with probability ``distractor_prob``.
    position_jitter_m : float
        The object's centroid is uniform in a disc of this radius around the camera target.
        The whole disc should lie in the nominal camera's view of the table (the camera of
        ``camera_height_m``, ``fov_y_rad``, ``width`` x ``height`` and ``camera_tilt_rad``; at
        the defaults, 0.207 m around the target), else a ``UserWarning`` says that some
        episodes' objects will be centred outside the image (a tilted or narrow camera with
        the default 3 cm jitter does that; it is allowed, as before). The check is exact for
        that camera but ignores the sensor's random hand-held tilt and height jitter: an
        episode's tilt moves the view by up to about ``camera_height_m * tan(tilt_max_rad)``
        (2.6 cm at the defaults), so a centroid near the edge of the nominal view can fall
        just outside one episode's image.
    render_mode : {None, "rgb_array", "depth_array"}
    render_size : (int, int)
        ``(width, height)`` of the ``rgb_array`` picture (default 256 x 256), each 1 to 4096.
    depth_supersample : int
        1 to 8 (default 1, one ray per pixel): with ``k > 1`` the depth is rendered at
        ``k W x k H`` and box-filtered to ``W x H`` (mean metres of each ``k x k`` block)
        before the sensor noise, so outline pixels mix table and object depths.
    """

    metadata = {"render_modes": ["rgb_array", "depth_array"], "render_fps": 2}

    def __init__(
        self,
        *,
        object_set: str = "train",
        object_pool_size: int | None = 1000,
        object_seed: int = 0,
        obs_mode: str = "uint8",
        width: int = 64,
        height: int = 64,
        fov_y_rad: float = float(np.deg2rad(45.0)),
        camera_height_m: float = 0.5,
        camera_target_xy=(0.0, 0.0),
        camera_tilt_rad=(0.0, 0.0),
        sensor_noise="kinect",
        height_range_m=DEFAULT_HEIGHT_RANGE_M,
        finger_radius_m: float = DEFAULT_FINGER_RADIUS_M,
        reward_mode: str = "score",
        success_bonus: float = 1.0,
        max_distractors: int = 0,
        distractor_prob: float = 0.5,
        position_jitter_m: float = 0.03,
        render_mode: str | None = None,
        render_size=(256, 256),
        depth_supersample: int = 1,
        robust_sigma_m: float = 0.001,
        robust_samples: int = 64,
    ) -> None:
        EzPickle.__init__(
            self,
            object_set=object_set,
            object_pool_size=object_pool_size,
            object_seed=object_seed,
            obs_mode=obs_mode,
            width=width,
            height=height,
            fov_y_rad=fov_y_rad,
            camera_height_m=camera_height_m,
            camera_target_xy=camera_target_xy,
            camera_tilt_rad=camera_tilt_rad,
            sensor_noise=sensor_noise,
            height_range_m=height_range_m,
            finger_radius_m=finger_radius_m,
            reward_mode=reward_mode,
            success_bonus=success_bonus,
            max_distractors=max_distractors,
            distractor_prob=distractor_prob,
            position_jitter_m=position_jitter_m,
            render_mode=render_mode,
            render_size=render_size,
            depth_supersample=depth_supersample,
            robust_sigma_m=robust_sigma_m,
            robust_samples=robust_samples,
        )

        def is_pair(v) -> bool:  # two finite real numbers
            return (
                not isinstance(v, (str, bytes))
                and np.ndim(v) == 1
                and len(v) == 2
                and all(is_finite_real(x) for x in v)
            )

        for name, v in (("width", width), ("height", height)):
            if not (is_integer(v) and 1 <= v <= MAX_IMAGE_SIDE):
                raise ValueError(
                    f"{name} must be an int number of pixels from 1 to {MAX_IMAGE_SIDE}, got {v!r}"
                )
        if not (
            is_pair(render_size)
            and all(is_integer(v) and 1 <= v <= MAX_IMAGE_SIDE for v in render_size)
        ):
            raise ValueError(
                f"render_size must be (width, height), two ints from 1 to "
                f"{MAX_IMAGE_SIDE} pixels (the off-screen GL buffer's limit), got "
                f"{render_size!r}"
            )
        if not (is_finite_real(fov_y_rad) and 0 < fov_y_rad < np.pi):
            raise ValueError(
                f"fov_y_rad must be a finite angle in radians in (0, pi), got {fov_y_rad!r}"
            )
        if not (is_finite_real(camera_height_m) and CAM_NEAR_M < camera_height_m < CAM_FAR_M):
            raise ValueError(
                f"camera_height_m must be a finite number of metres in "
                f"({CAM_NEAR_M}, {CAM_FAR_M}) (the depth camera's clipping "
                f"range), got {camera_height_m!r}"
            )
        if not is_pair(camera_target_xy):
            raise ValueError(
                f"camera_target_xy must be (x_m, y_m), two finite numbers, got {camera_target_xy!r}"
            )
        if not (
            object_pool_size is None or (is_integer(object_pool_size) and object_pool_size >= 1)
        ):
            raise ValueError(
                f"object_pool_size must be None or an int >= 1, got {object_pool_size!r}"
            )
        if not (is_integer(object_seed) and object_seed >= 0):
            raise ValueError(f"object_seed must be an int >= 0, got {object_seed!r}")
        if not (is_integer(max_distractors) and max_distractors >= 0):
            raise ValueError(f"max_distractors must be an int >= 0, got {max_distractors!r}")
        if not (is_finite_real(distractor_prob) and 0 <= distractor_prob <= 1):
            raise ValueError(f"distractor_prob must be a number in [0, 1], got {distractor_prob!r}")
        if not (is_finite_real(position_jitter_m) and position_jitter_m >= 0):
            raise ValueError(
                f"position_jitter_m must be a finite number of metres >= 0, got "
                f"{position_jitter_m!r}"
            )
        if not (is_pair(height_range_m) and height_range_m[1] > height_range_m[0]):
            raise ValueError(
                f"height_range_m must be (lo, hi), two finite numbers of metres "
                f"with hi > lo, got {height_range_m!r}"
            )
        if not (is_finite_real(finger_radius_m) and 0 <= finger_radius_m < 0.05):
            raise ValueError(
                f"finger_radius_m must be a number of metres in [0, 0.05), got {finger_radius_m!r}"
            )
        if not (is_integer(depth_supersample) and 1 <= depth_supersample <= 8):
            raise ValueError(
                f"depth_supersample must be an integer from 1 to 8 (1: no "
                f"supersampling), got {depth_supersample!r}"
            )
        if obs_mode not in ("uint8", "depth_m"):
            raise ValueError(f"obs_mode must be 'uint8' or 'depth_m', got {obs_mode!r}")
        if reward_mode not in REWARD_MODES:
            raise ValueError(f"reward_mode must be one of {REWARD_MODES}, got {reward_mode!r}")
        if not (
            isinstance(robust_sigma_m, (int, float, np.floating))
            and np.isfinite(robust_sigma_m)
            and 0 < robust_sigma_m < 0.05
        ):
            raise ValueError(
                f"robust_sigma_m must be a number of metres in (0, 0.05), got {robust_sigma_m!r}"
            )
        if not (is_integer(robust_samples) and 1 <= robust_samples <= 4096):
            raise ValueError(
                f"robust_samples must be an int from 1 to 4096, got {robust_samples!r}"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of "
                f"{self.metadata['render_modes']}, got {render_mode!r}"
            )
        if isinstance(sensor_noise, str):
            sensor_noise = SensorConfig.preset(sensor_noise)
        if not isinstance(sensor_noise, SensorConfig):
            raise ValueError("sensor_noise must be 'kinect', 'none' or a SensorConfig")
        lo, hi = (float(v) for v in height_range_m)
        self.render_mode = render_mode
        self.obs_mode = obs_mode
        self.sensor = sensor_noise
        self.height_range_m = (lo, hi)
        self.finger_radius_m = float(finger_radius_m)
        self.reward_mode = reward_mode
        self.robust_sigma_m = float(robust_sigma_m)
        self.robust_samples = int(robust_samples)
        self._errors = None  # (robust_samples, 3, 2) metres, this episode's finger errors
        if not is_finite_real(success_bonus):
            raise ValueError(
                f"success_bonus must be a finite number (not a bool), got {success_bonus!r}"
            )
        self.success_bonus = float(success_bonus)
        self.max_distractors = int(max_distractors)
        self.distractor_prob = float(distractor_prob)
        self.position_jitter_m = float(position_jitter_m)
        self.object_set = object_set
        self._sampler = ObjectSampler(object_set, object_pool_size, object_seed)
        self._nominal = dict(
            width=int(width),
            height=int(height),
            fov_y_rad=float(fov_y_rad),
            height_m=float(camera_height_m),
            target_xy=(float(camera_target_xy[0]), float(camera_target_xy[1])),
        )
        if not (is_pair(camera_tilt_rad) and all(abs(t) < np.deg2rad(30) for t in camera_tilt_rad)):
            raise ValueError(
                f"camera_tilt_rad must be two finite angles in radians, each below 30 degrees "
                f"in magnitude, got {camera_tilt_rad!r}"
            )
        self._tilt = (float(camera_tilt_rad[0]), float(camera_tilt_rad[1]))
        # Validates the camera arguments; the nominal camera (no random jitter).
        self._camera = self._nominal_camera = Camera.look_down(
            **self._nominal, tilt_x_rad=self._tilt[0], tilt_y_rad=self._tilt[1]
        )
        self._view_span_m = _view_span(self._nominal_camera)  # (metres) no wider object fits
        # Configurations whose images cannot show the object.
        tallest = tallest_height_m(object_set)
        if not (lo <= 0.0 and hi >= tallest):
            raise ValueError(
                f"height_range_m must contain the table (0) and the tallest object of the "
                f"{object_set!r} set ({tallest:g} m): lo <= 0 and hi >= {tallest:g}, got "
                f"{height_range_m!r}"
            )
        # the highest an object's top may be: below the near plane of the lowest camera
        self._top_limit_m = self._nominal["height_m"] - self.sensor.height_jitter_m - CAM_NEAR_M
        if not self._top_limit_m > tallest:
            raise ValueError(
                f"camera_height_m must put the camera's near clipping plane ({CAM_NEAR_M} m) "
                f"above the tallest object of the {object_set!r} set ({tallest:g} m): "
                f"camera_height_m - sensor height_jitter_m must exceed {tallest + CAM_NEAR_M:g} "
                f"m, got {camera_height_m!r} - {self.sensor.height_jitter_m!r}"
            )
        reach = _view_margin(self._nominal_camera, self._nominal["target_xy"])
        if reach < 0:
            raise ValueError(
                f"the camera does not see camera_target_xy {camera_target_xy!r} on the table "
                f"(camera_tilt_rad {camera_tilt_rad!r} turns the view {-reach:.3g} m past it, "
                f"for fov_y_rad {fov_y_rad!r}), so no object would be in the image: lower the "
                f"tilt or widen the field of view"
            )
        if self.position_jitter_m > reach:
            warnings.warn(
                f"position_jitter_m {position_jitter_m!r} is more than the nominal camera's view "
                f"of the table allows: it sees {reach:.4g} m around camera_target_xy in every "
                f"direction, so some episodes' objects will be centred outside the image",
                UserWarning,
                stacklevel=2,
            )
        # Objects known in advance become static meshes: the catalogue, the paper objects and
        # the reference shapes (see cage_env.scene).
        known = [named_object(n) for n in valid_object_names() if n not in FAMILY_NAMES]
        if object_set != "paper" and object_pool_size is not None:
            known += [self._sampler.pool_entry(i) for i in range(self._sampler.pool_size)]
        self._static_objects = known
        self._static_index = {_object_key(o): i for i, o in enumerate(known)}
        self._scene = CageScene(
            finger_radius_m=self.finger_radius_m,
            obs_size=(width, height),
            render_size=render_size,
            max_distractors=self.max_distractors,
            depth_supersample=int(depth_supersample),
            static_prisms=[(o.polygon, o.height_m) for o in known],
        )
        top = Camera.look_down(**self._nominal).table_footprint()  # what an untilted camera sees
        self._scene.set_top_view(
            self._nominal["target_xy"], float(np.ptp(top[:, 1])), self._nominal["height_m"]
        )
        self.action_space = spaces.Box(-1.0, 1.0, (6,), np.float32)
        if obs_mode == "uint8":
            self.observation_space = spaces.Box(0, 255, (height, width, 1), np.uint8)
        else:
            self.observation_space = spaces.Box(0.0, CAM_FAR_M, (height, width, 1), np.float32)
        # analytic.ConvexShape per object outline (object frame), oldest dropped first.
        self._shapes: dict[bytes, object] = {}
        self._rings: dict[bytes, tuple] = {}
        self._robustness: dict[bytes, float] = {}  # achievable robustness per object
        self._shapes_max = 1024 + (object_pool_size or 0)
        self._oracle = OracleMargins()
        self._obj: ConvexObject | None = None
        self._obs = None
        self._result = None  # (fingers, evaluation) after step

    # ------------------------------------------------------------------ frames
    @property
    def object_polygon(self) -> np.ndarray:
        """The current object's exact outline ``(N, 2)``, world frame, metres, CCW."""
        if self._obj is None:
            raise RuntimeError("call reset() first")
        return self._poly.copy()

    @property
    def object(self) -> ConvexObject:
        """The current episode's :class:`~cage_env.objects.ConvexObject`."""
        if self._obj is None:
            raise RuntimeError("call reset() first")
        return self._obj

    @property
    def camera(self) -> Camera:
        """The current episode's depth camera (the nominal one before the first reset)."""
        return self._camera

    def action_to_world(self, action) -> np.ndarray:
        """Finger positions ``(3, 2)`` (world frame, metres) of an action ``(6,)`` or
        ``(3, 2)`` in [-1, 1] (not clipped here), through the current camera
        (:func:`analytic.frames.action_to_world`)."""
        return action_to_world(action, self._camera)

    def world_to_action(self, fingers) -> np.ndarray:
        """Inverse of :meth:`action_to_world`: ``(6,)`` float32 for ``fingers (3, 2)`` world
        metres (may fall outside [-1, 1] for points outside the view)."""
        return world_to_action(fingers, self._camera)

    # ------------------------------------------------------------------ episode
    def _resolve_object(self, spec) -> ConvexObject:
        if spec is None:
            return self._sampler.sample(self.np_random)
        if isinstance(spec, ConvexObject):
            return spec
        if isinstance(spec, str):
            split = self.object_set if self.object_set != "paper" else "train"
            return named_object(spec, self.np_random, split)
        return ConvexObject.from_polygon(spec)

    def _check_given_object(self, obj: ConvexObject) -> ConvexObject:
        """An object given to :meth:`reset` (not drawn from the set): :meth:`_check_object`,
        and small enough to be whole in the image (an outline in millimetres is not)."""
        span = obj.diameter_m
        if not span <= self._view_span_m:
            raise ValueError(
                f"the object is {span:.3g} m across: it is never whole in the camera's view "
                f"of the table ({self._view_span_m:.3g} m across); outlines are in metres (one "
                "in millimetres is 1000 times too large)"
            )
        return self._check_object(obj)

    def _check_object(self, obj: ConvexObject) -> ConvexObject:
        if len(obj.polygon) > RING:
            raise ValueError(f"objects may have at most {RING} vertices, got {len(obj.polygon)}")
        lowest = self._top_limit_m
        if not obj.height_m < lowest:
            raise ValueError(
                f"the object is {obj.height_m:g} m tall: its top must be below the camera's "
                f"near clipping plane ({lowest:g} m above the table at the camera's lowest)"
            )
        return obj

    def _resolve_pose(self, pose) -> np.ndarray:
        if pose is None:
            r = self.position_jitter_m * np.sqrt(self.np_random.random())
            phi, theta = self.np_random.uniform(0, 2 * np.pi, size=2)
            tx, ty = self._nominal["target_xy"]
            return np.array([tx + r * np.cos(phi), ty + r * np.sin(phi), theta])
        try:
            p = np.asarray(pose, dtype=np.float64)
        except (TypeError, ValueError):
            p = np.zeros(0)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"options['pose'] must be finite (x_m, y_m, theta_rad), got {pose!r}")
        margin = _view_margin(self._nominal_camera, p[:2])
        if margin < 0:
            raise ValueError(
                f"options['pose'] puts the object's centre ({p[0]:g}, {p[1]:g}) m outside the "
                f"camera's view of the table ({-margin:.3g} m past its edge); the centre must "
                f"be in the image of the nominal camera, which looks at camera_target_xy "
                f"{self._nominal['target_xy']}"
            )
        return p

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        # The options that need no random draw are checked before the seed is applied.
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(
                f"options must be a dict (keys {_OPTION_KEYS}) or None, got "
                f"{type(options).__name__} {options!r}"
            )
        options = {} if options is None else options
        unknown = set(options) - set(_OPTION_KEYS)
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; valid: {_OPTION_KEYS}")
        spec, fixed_pose = options.get("object"), options.get("pose")
        if fixed_pose is not None:
            fixed_pose = self._resolve_pose(fixed_pose)
        if isinstance(spec, str):
            if spec not in valid_object_names():
                named_object(spec)  # raises, listing the valid names
        elif spec is not None:  # a ConvexObject or points: no random draw
            spec = self._check_given_object(self._resolve_object(spec))
        super().reset(seed=seed)
        # a ConvexObject here is checked already (above); a name or None is drawn now
        obj = (
            spec
            if isinstance(spec, ConvexObject)
            else self._check_object(self._resolve_object(spec))
        )
        pose = self._resolve_pose(None) if fixed_pose is None else fixed_pose
        poly = obj.at_pose(pose)
        rng = self.np_random
        present = int((rng.random(self.max_distractors) < self.distractor_prob).sum())
        distractors = sample_distractors(poly, present, rng) if present else []
        tx, ty, dh = self.sensor.sample_camera_jitter(rng)
        nominal = dict(self._nominal, height_m=self._nominal["height_m"] + dh)
        self._camera = Camera.look_down(
            **nominal, tilt_x_rad=self._tilt[0] + tx, tilt_y_rad=self._tilt[1] + ty
        )

        scene = self._scene
        scene.set_target(
            obj.polygon, obj.height_m, pose, static_index=self._static_index.get(_object_key(obj))
        )
        scene.set_distractors(distractors)
        scene.set_fingers(None)
        scene.set_camera(self._camera)
        depth = apply_sensor_noise(scene.render_depth(), self.sensor, rng)
        if self.obs_mode == "uint8":
            # missing readings (depth 0) encode as the table, see cage_env.sensor
            h = height_above_table(depth, self._camera, missing=0.0)
            obs = encode_height_uint8(h, self.height_range_m)[..., None]
        else:
            obs = np.clip(depth, 0.0, CAM_FAR_M)[..., None]
        self._obj, self._pose, self._poly, self._obs = obj, pose, poly, obs
        ring_local, self._ring_mask = self._ring_of(obj)
        self._ring = obj.at_pose_points(ring_local, pose)
        self._distractors = distractors
        self._result = None
        if self.reward_mode == "robust":
            self._errors = rng.normal(0.0, self.robust_sigma_m, size=(self.robust_samples, 3, 2))
        info = {
            "object_polygon": self._ring.copy(),
            "object_vertex_mask": self._ring_mask.copy(),
            "object_name": obj.name,
            "object_family": obj.family,
            "object_height_m": obj.height_m,
            "object_pose": pose.copy(),
            "object_robustness": self._object_robustness(obj),
            "finger_radius_m": self.finger_radius_m,
            "height_range_m": self.height_range_m,
            "camera": self._camera.as_dict(),
        }
        return obs.copy(), info

    def _object_robustness(self, obj: ConvexObject) -> float:
        """Achievable robustness of ``obj`` at 1 mm with this env's fingers (table or cache),
        memoised per object so that an episode pays one dict lookup."""
        key = _object_key(obj)
        hit = self._robustness.get(key)
        if hit is None:
            from .catalogue import achievable_robustness

            if len(self._robustness) >= self._shapes_max:
                del self._robustness[next(iter(self._robustness))]
            # kept on disk for catalogue shapes, which the next process meets again
            persist = self._sampler.pool_size is not None
            hit = achievable_robustness(obj.polygon, self.finger_radius_m, persist=persist)
            self._robustness[key] = hit
        return hit

    def _ring_of(self, obj: ConvexObject):
        """The object's outline as ``RING`` points (object frame) and its vertex mask, cached."""
        key = _object_key(obj)
        hit = self._rings.get(key)
        if hit is None:
            if len(self._rings) >= self._shapes_max:
                del self._rings[next(iter(self._rings))]
            hit = resample_ring(obj.polygon, RING, return_mask=True)
            self._rings[key] = hit
        return hit

    def _shape(self, obj: ConvexObject):
        from analytic import ConvexShape

        key = _object_key(obj)
        shape = self._shapes.get(key)
        if shape is None:
            if len(self._shapes) >= self._shapes_max:
                del self._shapes[next(iter(self._shapes))]
            shape = ConvexShape(obj.polygon, finger_radius=self.finger_radius_m)
            self._shapes[key] = shape
        return shape

    def precompute_shapes(self) -> int:
        """Build the evaluator's per-shape data (``analytic.ConvexShape``, about 2 ms each) for
        every catalogue and named object now rather than on first use; returns how many.
        Steady-state speed from the first episode on (see ``experiments/bench_env.py``)."""
        for key, i in self._static_index.items():
            if key not in self._shapes:
                self._shape(self._static_objects[i])
        return len(self._static_index)

    def step(self, action):
        if self._obj is None:
            raise RuntimeError("call reset() before step()")
        if self._result is not None:
            raise RuntimeError("the episode has ended (one step per episode): call reset()")
        try:
            a = np.asarray(action)
        except (TypeError, ValueError):  # a ragged nesting of sequences, ...
            raise ValueError(
                f"action must be an array of 6 real numbers (three x, y image points) laid "
                f"out (6,) or (3, 2), got {action!r}"
            ) from None
        if not is_action_layout(a.shape):
            raise ValueError(
                f"action must have 6 values (three x, y image points) laid out (6,) or (3, 2) "
                f"(one row per finger), axes of length 1 aside, got shape {a.shape}"
            )
        if a.dtype.kind not in "iuf":
            raise ValueError(
                f"action must be real numbers (an integer or floating dtype; not bool, "
                f"complex, string or object), got dtype {a.dtype}"
            )
        a = a.astype(np.float64).reshape(6)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        clipped = bool(np.any(np.abs(a) > 1.0))
        fingers = self.action_to_world(np.clip(a, -1.0, 1.0))
        from analytic import evaluate

        # Evaluate in the object's own frame (the verdict is invariant under rigid motions),
        # so that the evaluator's per-shape set-up is cached per object, not per pose.
        x, y, th = self._pose
        c, s = np.cos(th), np.sin(th)
        local = (fingers - [x, y]) @ np.array([[c, -s], [s, c]])
        ev = evaluate(self._shape(self._obj), local)
        oracle = robust = None
        if self.reward_mode == "oracle_ratio":
            oracle = self._oracle.get(self._obj.polygon, self.finger_radius_m)
        if self.reward_mode == "robust":
            from analytic.robust import robust_success_batch

            robust = float(
                robust_success_batch(
                    self._shape(self._obj), local[None], self.robust_sigma_m, errors=self._errors
                )[0]
            )
        terms = reward_terms(
            ev,
            scale_m=float(np.sqrt(self._obj.area_m2)),
            success_bonus=self.success_bonus,
            oracle_margin=oracle,
            robust_success=robust,
        )
        self._result = (fingers, ev)
        info = {
            "object_polygon": self._ring.copy(),
            "object_vertex_mask": self._ring_mask.copy(),
            "object_name": self._obj.name,
            "object_robustness": self._object_robustness(self._obj),
            "finger_radius_m": self.finger_radius_m,
            "fingers": fingers,
            "valid": bool(ev.valid),
            "translational": bool(ev.translational),
            "complete": bool(ev.complete),
            "is_success": bool(ev.complete),
            "margin": float(ev.margin),
            "score": float(ev.score),
            "penetration": float(ev.penetration),
            "reason": str(ev.reason),
            # nan (not a translational cage) becomes 0: infos hold no nan, so that equal
            # episodes give equal infos.
            "rotation_range": np.nan_to_num(
                np.array(ev.rotation_range, dtype=np.float64), nan=0.0, posinf=np.inf
            ),
            "action_clipped": clipped,
            **terms.as_info(),
        }
        if self.reward_mode == "oracle_ratio":
            info["oracle_margin"] = 0.0 if oracle is None else oracle
        if self.reward_mode == "robust":
            info["robust_success"] = robust
        return self._obs.copy(), float(terms.total), True, False, info

    # ------------------------------------------------------------------ rendering
    def _verdict(self) -> str:
        if self._result is None:
            return "none"
        ev = self._result[1]
        if not ev.valid:
            return "invalid"
        return "complete" if ev.complete else ("translational" if ev.translational else "open")

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode="
                "'rgb_array' or 'depth_array' to the constructor"
            )
            return None
        if self._obj is None:
            raise RuntimeError("call reset() before render()")
        verdict = self._verdict()
        fingers = None if self._result is None else self._result[0]
        self._scene.set_fingers(fingers, rgba=_VERDICT_RGBA[verdict])
        try:
            if self.render_mode == "depth_array":
                return self._scene.render_depth().copy()
            img = self._scene.render_rgb()
        finally:
            self._scene.set_fingers(None)
        b = max(2, img.shape[0] // 64)  # the verdict as a coloured frame
        colour = (255 * np.array(_VERDICT_RGBA[verdict][:3])).astype(np.uint8)
        img[:b], img[-b:], img[:, :b], img[:, -b:] = colour, colour, colour, colour
        return img

    def close(self) -> None:
        scene = getattr(self, "_scene", None)
        if scene is not None:
            scene.close()
        super().close()
