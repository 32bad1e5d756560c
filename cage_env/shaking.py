"""MuJoCo check of caging verdicts: shake a planar convex object inside three fixed fingers.

The object is a convex prism (a MuJoCo mesh, ``thickness_m`` tall, centred on z = 0) with three
joints (slide x, slide y, hinge z: it moves in the table plane and cannot tip or leave it);
gravity is off and there is no table, so nothing but the fingers touches it. The fingers are
fixed at the given ``(3, 2)`` world positions (metres) and have radius ``finger_radius_m``.

*Finger geometry.* A finger is a vertical cylinder; in this model it is, by default, a sphere of
the same radius at the object's mid-height (``finger_geom="sphere"``). Because the object can
neither tilt nor move in z, and the sphere (radius < thickness / 2) only reaches the prism's
vertical faces, it touches the object exactly where the cylinder would, at its equator: the
planar geometry is the same disc of radius r. The reason is MuJoCo's collision accuracy: its
sphere-mesh contacts are exact (a point-polytope distance), whereas cylinder-mesh and
capsule-mesh contacts (``finger_geom="cylinder"`` / ``"capsule"``, kept for comparison) now and
then report a wrong normal (we measured up to 76 degrees) or depth (up to 90 um): a cylinder
finger jammed a sliding object by a normal flipping every step, and a capsule let a rotating
object sink 0.4 mm into it.

Contacts are frictionless by default (``condim=1``) and stiff (time constant two timesteps,
impedance 0.99 to 0.999, margin 0). The planar joints are viscously damped (rates
``damping_per_s`` and ``angular_damping_per_s``) so that the object does not fly arbitrarily
fast between pulses.

Each placement is shaken in several *episodes* of piecewise-constant force and torque pulses:

- ``random`` episodes: each pulse has a uniformly random direction, a force magnitude up to
  ``accel_per_size * circumradius * mass`` and a torque up to ``angular_accel * inertia``;
- ``adversarial`` episodes: before each pulse the object's current pose is read and the
  analytic evaluator (:func:`analytic.evaluate`) is run on the fingers seen from the object's
  frame. Where the object is not translationally caged at its current orientation, its
  orientation is locked (a joint equality, i.e. an adversarial torque) and it is pushed out
  through the gap of the pair whose C-obstacles do not overlap (perpendicular to the pair's
  segment, away from the third finger), or away from the fingers' centroid when every pair
  overlaps. Where it is a translational cage with a finite escape angle, it is turned towards
  the nearer escape (ccw = +z) while random forces shake it. Where the current pose is a
  complete cage, it is pressed into the narrowest pair gap with a random torque.

**Escape** (:func:`escape_reach`): the object's centre gets farther from the fingers' centroid
``g`` than ``reach = max_i |p_i - g| + finger_radius + circumradius`` (circumradius about the
object's centroid). Then the object's circumscribed disc and the disc holding every finger are
disjoint, so a line separates the object from all fingers and it can translate away to
infinity: it is in the unbounded free component. A caged object (bounded component) can never
get there without passing through a finger, so rattling inside a cage cannot be mistaken for an
escape; the simulation's only way to fake one is tunnelling, which the reported contact
penetration depths (``max_penetration_m``) rule out.

Example
-------
>>> import numpy as np
>>> from cage_env.shaking import ShakingScene
>>> tri = np.array([[0, 0], [0.1, 0], [0.05, 0.0866]])          # (3, 2) metres
>>> r = 0.002                                                    # finger radius, metres
>>> mids = np.array([[0.05, 0.0], [0.075, 0.0433], [0.025, 0.0433]])
>>> out = mids - tri.mean(axis=0)
>>> out /= np.linalg.norm(out, axis=1, keepdims=True)
>>> scene = ShakingScene(tri, finger_radius_m=r)
>>> scene.shake(mids + (r + 0.001) * out, np.random.default_rng(0)).escaped   # caged
False
>>> scene.shake(mids + (r + 0.03) * out, np.random.default_rng(0)).escaped    # too far apart
True
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import mujoco
import mujoco.rollout
import numpy as np

from analytic import ConvexShape, evaluate, translational_batch
from analytic.checks import is_finite_real, is_integer
from analytic.geometry import polygon_mass_moments

__all__ = [
    "EpisodeResult",
    "ShakeConfig",
    "ShakeResult",
    "ShakingScene",
    "build_mjcf",
    "escape_reach",
    "has_escaped",
]

_STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS.value
_CONTROL_SPEC = mujoco.mjtState.mjSTATE_CTRL.value | mujoco.mjtState.mjSTATE_EQ_ACTIVE.value
_PAIRS = ((0, 1, 2), (1, 2, 0), (2, 0, 1))  # (i, j, third finger k)
_FINGER_GEOMS = ("sphere", "cylinder", "capsule")


@dataclass(frozen=True)
class ShakeConfig:
    """Simulation and pulse settings (SI units).

    ``accel_per_size`` is the peak linear acceleration per metre of object circumradius
    (1/s^2), so big and small objects are shaken alike; ``angular_accel`` (rad/s^2) is the peak
    angular acceleration of the torque pulses. ``explore`` is the probability that an
    adversarial pulse is replaced by a random one (0 by default: random torques knock the object
    out of the narrow orientation window in which a near miss's gap is open). ``finger_geom``:
    see the module docstring.
    """

    timestep_s: float = 0.00025
    episode_s: float = 3.0
    pulse_s: float = 0.05
    n_random: int = 1
    n_adversarial: int = 3
    accel_per_size: float = 20.0
    angular_accel: float = 30.0
    damping_per_s: float = 6.0
    angular_damping_per_s: float = 6.0
    friction: float = 0.0
    thickness_m: float = 0.02
    finger_geom: str = "sphere"
    finger_half_height_m: float = 0.05
    density_kg_m3: float = 500.0
    explore: float = 0.0

    def __post_init__(self) -> None:
        positive = (
            "timestep_s",
            "episode_s",
            "pulse_s",
            "accel_per_size",
            "angular_accel",
            "thickness_m",
            "finger_half_height_m",
            "density_kg_m3",
        )
        for name in positive:
            v = getattr(self, name)
            if not (is_finite_real(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if not (is_finite_real(self.explore) and 0 <= self.explore <= 1):
            raise ValueError(f"explore must be a probability in [0, 1], got {self.explore!r}")
        for name in ("damping_per_s", "angular_damping_per_s", "friction"):
            v = getattr(self, name)
            if not (is_finite_real(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        counts = (self.n_random, self.n_adversarial)
        if not all(is_integer(n) and n >= 0 for n in counts) or sum(counts) < 1:
            raise ValueError(
                "n_random and n_adversarial must be integers >= 0 with at least one episode, "
                f"got {counts!r}"
            )
        if self.finger_geom not in _FINGER_GEOMS:
            raise ValueError(
                f"finger_geom must be one of {_FINGER_GEOMS}, got {self.finger_geom!r}"
            )
        if self.finger_half_height_m <= self.thickness_m / 2:
            raise ValueError(
                "fingers must be taller than the object (finger_half_height_m > thickness_m / 2)"
            )
        if self.pulse_s < self.timestep_s:
            raise ValueError("pulse_s must be at least one timestep")

    @property
    def pulse_steps(self) -> int:
        return max(1, round(self.pulse_s / self.timestep_s))

    @property
    def n_pulses(self) -> int:
        return max(1, math.ceil(self.episode_s / (self.pulse_steps * self.timestep_s)))


@dataclass(frozen=True)
class EpisodeResult:
    """One shaking episode. Distances in metres, world frame; times in seconds."""

    kind: str
    escaped: bool
    escape_time_s: float
    max_penetration_m: float
    max_distance_m: float
    final_rotation_rad: float


@dataclass(frozen=True)
class ShakeResult:
    """All episodes of one placement; ``escaped`` when any episode escaped."""

    escaped: bool
    episodes: tuple[EpisodeResult, ...]
    max_penetration_m: float
    reach_m: float
    fingers: np.ndarray = field(repr=False)  # (3, 2) world frame, metres


def escape_reach(vertices, fingers, finger_radius_m: float) -> tuple[np.ndarray, float]:
    """The fingers' centroid ``g`` (2,) and the escape distance ``reach`` (metres).

    ``reach = max_i |p_i - g| + finger_radius_m + circumradius``, the circumradius taken about
    the object's area centroid (its body origin in the simulation).

    >>> import numpy as np
    >>> sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * 0.05
    >>> g, reach = escape_reach(sq, [[0.1, 0], [-0.1, 0], [0, 0.1]], 0.002)
    >>> np.round(g, 4).tolist(), round(reach, 4)
    ([0.0, 0.0333], 0.1781)
    """
    shape = ConvexShape(vertices)
    f = _as_fingers(fingers)
    g = f.mean(axis=0)
    rho = float(np.max(np.linalg.norm(shape.vertices - shape.centroid, axis=1)))
    return g, float(np.max(np.linalg.norm(f - g, axis=1)) + float(finger_radius_m) + rho)


def has_escaped(center, g, reach: float) -> np.ndarray:
    """True where the object's centre (..., 2) is strictly farther than ``reach`` from ``g``.

    >>> has_escaped([[0.0, 0.3], [0.0, 0.1]], [0.0, 0.0], 0.2).tolist()
    [True, False]
    """
    c = np.asarray(center, dtype=float)
    return np.linalg.norm(c - np.asarray(g, dtype=float), axis=-1) > float(reach)


def _as_fingers(fingers) -> np.ndarray:
    try:
        f = np.array(fingers, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"fingers must be a (3, 2) array of numbers: {exc}") from None
    if f.shape != (3, 2) or not np.all(np.isfinite(f)):
        raise ValueError(
            f"fingers must be a finite (3, 2) array (world frame, metres), got shape {f.shape}"
        )
    return f


def _mass_properties(local: np.ndarray, thickness: float, density: float):
    """Mass (kg) and z moment of inertia about the centroid (kg m^2) of a CCW prism."""
    area, jz = polygon_mass_moments(local)
    return density * thickness * area, density * thickness * jz


def _finger_radius(finger_radius_m) -> float:
    """``finger_radius_m`` as a float if it is a finite number of metres > 0, else ValueError
    (the check of :func:`build_mjcf` and :class:`ShakingScene`)."""
    if not (is_finite_real(finger_radius_m) and finger_radius_m > 0):
        raise ValueError(f"finger_radius_m must be > 0 metres, got {finger_radius_m!r}")
    return float(finger_radius_m)


def build_mjcf(local_vertices, finger_radius_m: float, config: ShakeConfig) -> str:
    """The MJCF model: the object (vertices (N, 2) metres about its centroid, CCW) as a prism
    body with slide x, slide y and hinge z, three static fingers (bodies ``finger0..2``, placed
    by ``model.body_pos``; geometry ``config.finger_geom``), motors on the three joints, a
    lockable hinge and a sensor of the deepest object contact.

    >>> import mujoco
    >>> xml = build_mjcf([[-0.05, -0.03], [0.05, -0.03], [0.0, 0.06]], 0.002, ShakeConfig())
    >>> m = mujoco.MjModel.from_xml_string(xml)
    >>> m.nq, m.nu, m.neq
    (3, 3, 1)
    """
    local = np.asarray(local_vertices, dtype=float)
    if local.ndim != 2 or local.shape[1] != 2 or len(local) < 3:
        raise ValueError(f"local_vertices must be an (N, 2) array, N >= 3, got {local.shape}")
    r = _finger_radius(finger_radius_m)
    c = config
    if c.finger_geom == "sphere" and r >= c.thickness_m / 2:
        raise ValueError(
            f"a sphere finger needs finger_radius_m < thickness_m / 2 "
            f"({c.thickness_m / 2} m), got {r}"
        )
    mass, iz = _mass_properties(local, c.thickness_m, c.density_kg_m3)
    if not (mass > 0 and iz > 0):
        raise ValueError("the object polygon must be counter-clockwise with positive area")
    h = c.thickness_m / 2
    verts = " ".join(f"{x:.12g} {y:.12g} {z:.12g}" for z in (-h, h) for x, y in local)
    tc = 2 * c.timestep_s
    solref, solimp = f"{tc:.6g} 1", "0.99 0.999 0.0001"
    if c.friction > 0:
        contact = f'condim="3" friction="{c.friction:.6g} 0.005 0.0001"'
    else:
        contact = 'condim="1"'
    geom = f'{contact} solref="{solref}" solimp="{solimp}" margin="0" gap="0"'
    size = f"{r:.9g}" + ("" if c.finger_geom == "sphere" else f" {c.finger_half_height_m:.9g}")
    fingers = "\n".join(
        f'  <body name="finger{i}" pos="0 0 0"><geom name="finger{i}" type="{c.finger_geom}" '
        f'size="{size}" contype="0" conaffinity="1" {geom}/></body>'
        for i in range(3)
    )
    lin, ang = mass * c.damping_per_s, iz * c.angular_damping_per_s
    return f"""<mujoco model="shaking">
 <option timestep="{c.timestep_s:.9g}" gravity="0 0 0" integrator="implicitfast"/>
 <asset><mesh name="object" vertex="{verts}"/></asset>
 <worldbody>
  <body name="object" pos="0 0 0">
   <joint name="x" type="slide" axis="1 0 0" damping="{lin:.9g}"/>
   <joint name="y" type="slide" axis="0 1 0" damping="{lin:.9g}"/>
   <joint name="theta" type="hinge" axis="0 0 1" damping="{ang:.9g}"/>
   <inertial pos="0 0 0" mass="{mass:.9g}" diaginertia="{iz:.9g} {iz:.9g} {iz:.9g}"/>
   <geom name="object" type="mesh" mesh="object" contype="1" conaffinity="1" {geom}/>
  </body>
{fingers}
 </worldbody>
 <equality>
  <joint name="lock" joint1="theta" polycoef="0 0 0 0 0" active="false" solref="{solref}"/>
 </equality>
 <actuator>
  <motor name="fx" joint="x"/><motor name="fy" joint="y"/><motor name="tz" joint="theta"/>
 </actuator>
 <sensor><contact name="deepest" body1="object" data="found dist" reduce="mindist" num="1"/>
 </sensor>
</mujoco>"""


class ShakingScene:
    """One object, compiled once; :meth:`shake` places the fingers and shakes it.

    Parameters
    ----------
    vertices : (N, 2) array_like
        The object's polygon, world frame, metres (its convex hull is used).
    finger_radius_m : float
        Radius of the (disc) fingers, metres (> 0). Give the same radius to
        ``analytic.ConvexShape(..., finger_radius=...)`` to compare verdicts.
    config : ShakeConfig
    """

    def __init__(self, vertices, finger_radius_m: float, config: ShakeConfig | None = None):
        self.config = config or ShakeConfig()
        self.finger_radius_m = _finger_radius(finger_radius_m)
        shape = ConvexShape(vertices)
        self.vertices = shape.vertices  # (N, 2) world, metres, CCW
        self.centroid = np.asarray(shape.centroid, dtype=float)  # (2,) world, metres
        self.local = self.vertices - self.centroid  # (N, 2) object frame, metres
        self.circumradius_m = float(np.max(np.linalg.norm(self.local, axis=1)))
        # the adversary's view of the object: the true finger radius, or (when soft contacts let
        # a finger sink in, which the evaluator calls invalid) slightly thinner ones
        slacks = [0.0] + [s for s in (1e-5, 5e-5, 2e-4) if s < 0.5 * self.finger_radius_m]
        self._adv_shapes = [
            ConvexShape(self.local, finger_radius=self.finger_radius_m - s) for s in slacks
        ]
        base = mujoco.MjModel.from_xml_string(
            build_mjcf(self.local, self.finger_radius_m, self.config)
        )
        base.body_pos[base.body("object").id, :2] = self.centroid
        n_ep = self.config.n_random + self.config.n_adversarial
        self._models = [base] + [copy.copy(base) for _ in range(n_ep - 1)]
        self._finger_ids = [base.body(f"finger{i}").id for i in range(3)]
        self._data = mujoco.MjData(base)
        self._rollout = mujoco.rollout.Rollout(nthread=0)
        mujoco.mj_resetData(base, self._data)
        self._state0 = np.empty(mujoco.mj_stateSize(base, _STATE_SPEC))
        mujoco.mj_getState(base, self._data, self._state0, _STATE_SPEC)
        self.mass_kg = float(base.body_mass[base.body("object").id])
        self.inertia_kgm2 = float(base.body_inertia[base.body("object").id][2])

    def close(self) -> None:
        """Stop the rollout's thread pool."""
        self._rollout.close()

    def world_vertices(self, qpos) -> np.ndarray:
        """The object's polygon (N, 2), world frame, metres, at joint positions (x, y, theta)."""
        q = np.asarray(qpos, dtype=float)
        c, s = math.cos(q[2]), math.sin(q[2])
        return self.local @ np.array([[c, s], [-s, c]]) + self.centroid + q[:2]

    def _check_placement(self, f: np.ndarray) -> None:
        # signed distance of each finger centre to the (convex, CCW) polygon
        e = np.roll(self.vertices, -1, axis=0) - self.vertices
        n = np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1)[:, None]
        h = np.einsum("ij,ij->i", n, self.vertices)
        for i, p in enumerate(f):
            side = n @ p - h
            if side.max() <= 0:
                dist = float(side.max())
            else:
                t = np.clip(
                    np.einsum("ij,ij->i", p - self.vertices, e) / np.einsum("ij,ij->i", e, e), 0, 1
                )
                dist = float(np.min(np.linalg.norm(self.vertices + t[:, None] * e - p, axis=1)))
            if dist < self.finger_radius_m - 1e-9:
                raise ValueError(
                    f"finger {i} penetrates the object by "
                    f"{self.finger_radius_m - dist:.3g} m; shake needs a valid "
                    "placement"
                )

    def shake(self, fingers, rng: np.random.Generator) -> ShakeResult:
        """Shake the object (at its given pose) inside fingers (3, 2) (world frame, metres).

        Raises ValueError when a finger penetrates the object.
        """
        if not isinstance(rng, np.random.Generator):
            raise ValueError("rng must be a numpy.random.Generator")
        f = _as_fingers(fingers)
        self._check_placement(f)
        c = self.config
        for m in self._models:
            for i, b in enumerate(self._finger_ids):
                m.body_pos[b, :2] = f[i]
        g, reach = escape_reach(self.vertices, f, self.finger_radius_m)
        kinds = ["adversarial"] * c.n_adversarial + ["random"] * c.n_random
        n_ep = len(kinds)
        state = np.tile(self._state0, (n_ep, 1))
        active = list(range(n_ep))
        escaped = [False] * n_ep
        t_escape = [math.nan] * n_ep
        pen = np.zeros(n_ep)
        dmax = np.zeros(n_ep)
        steps = c.pulse_steps
        for pulse in range(c.n_pulses):
            if not active:
                break
            ctrl = np.zeros((len(active), 1, 4))
            for row, e in enumerate(active):
                q = state[e, 1:4]
                if kinds[e] == "adversarial":
                    ctrl[row, 0], lock = self._adversarial(f, q, rng)
                    self._models[e].eq_data[0, 0] = q[2]
                    ctrl[row, 0, 3] = 1.0 if lock else 0.0
                else:
                    ctrl[row, 0, :3] = self._random_pulse(rng)
            st, sd = self._rollout.rollout(
                [self._models[e] for e in active],
                [self._data],
                state[active],
                ctrl,
                control_spec=_CONTROL_SPEC,
                nstep=steps,
            )
            centre = self.centroid + st[:, :, 1:3]
            dist = np.linalg.norm(centre - g, axis=-1)  # (batch, steps)
            depth = np.where(sd[:, :, 0] > 0, -sd[:, :, 1], 0.0)
            keep = []
            for row, e in enumerate(active):
                out = np.flatnonzero(dist[row] > reach)
                last = out[0] + 1 if out.size else steps
                pen[e] = max(pen[e], float(depth[row, :last].max(initial=0.0)))
                dmax[e] = max(dmax[e], float(dist[row, :last].max()))
                state[e] = st[row, last - 1]
                if out.size:
                    escaped[e] = True
                    t_escape[e] = (pulse * steps + out[0] + 1) * c.timestep_s
                else:
                    keep.append(e)
            active = keep
        episodes = tuple(
            EpisodeResult(
                kinds[e], escaped[e], t_escape[e], float(pen[e]), float(dmax[e]), float(state[e, 3])
            )
            for e in range(n_ep)
        )
        return ShakeResult(any(escaped), episodes, float(pen.max()), reach, f)

    # -- pulses ---------------------------------------------------------------------------

    def _force_scale(self) -> float:
        return self.mass_kg * self.config.accel_per_size * self.circumradius_m

    def _torque_scale(self) -> float:
        return self.inertia_kgm2 * self.config.angular_accel

    def _random_pulse(self, rng: np.random.Generator) -> np.ndarray:
        a = rng.uniform(0, 2 * np.pi)
        fmag = self._force_scale() * rng.uniform(0.2, 1.0)
        return np.array(
            [fmag * math.cos(a), fmag * math.sin(a), self._torque_scale() * rng.uniform(-1.0, 1.0)]
        )

    def _pair_margins(self, shape: ConvexShape, fb: np.ndarray) -> np.ndarray:
        """Exp. (5) of each finger pair (3,) in the object frame, via the evaluator: a triplet
        (p_i, p_j, p_j) has the pair margins (ij, ij, jj), and jj > 0, so its margin is the ij
        pair's exactly whenever that is negative (an open gap); for positive values it is
        min(ij, jj), good enough to pick the narrowest pair to press into."""
        trip = np.stack([fb[[i, j, j]] for i, j, _ in _PAIRS])
        return translational_batch(shape, trip).margin

    def _adversarial(self, f: np.ndarray, q: np.ndarray, rng: np.random.Generator):
        """Control (fx, fy, tz, -) (world frame, N and N m) and whether to lock rotation."""
        c, s = math.cos(q[2]), math.sin(q[2])
        rot = np.array([[c, -s], [s, c]])  # object frame -> world
        centre = self.centroid + q[:2]
        fb = (f - centre) @ rot  # fingers in the object frame
        fs, ts = self._force_scale(), self._torque_scale()
        u = np.zeros(4)
        if rng.uniform() < self.config.explore:
            u[:3] = self._random_pulse(rng)
            return u, False
        for shape in self._adv_shapes:
            ev = evaluate(shape, fb)
            if ev.valid:
                break
        else:
            u[:3] = self._random_pulse(rng)
            return u, False
        if not ev.translational:
            pm = self._pair_margins(shape, fb)
            k = int(np.argmin(pm))
            if pm[k] < 0:
                d = self._away_from_pair(f, *_PAIRS[k])
            else:
                d = centre - f.mean(axis=0)
                n = np.linalg.norm(d)
                d = d / n if n > 1e-9 else _unit(rng)
            u[:2] = fs * (d + 0.1 * _unit(rng))
            return u, True
        e_ccw, e_cw = ev.escape_angle
        if math.isfinite(e_ccw) or math.isfinite(e_cw):
            side = 1.0 if e_ccw <= e_cw else -1.0
            u[:2] = fs * rng.uniform(0.2, 1.0) * _unit(rng)
            u[2] = side * ts * rng.uniform(0.5, 1.0)
            return u, False
        pm = self._pair_margins(shape, fb)
        k = int(np.argmin(pm))
        u[:2] = fs * rng.uniform(0.5, 1.0) * self._away_from_pair(f, *_PAIRS[k])
        u[2] = ts * rng.uniform(-1.0, 1.0)
        return u, False

    @staticmethod
    def _away_from_pair(f: np.ndarray, i: int, j: int, k: int) -> np.ndarray:
        """Unit normal (2,) of segment p_i p_j, pointing away from p_k (world frame)."""
        e = f[j] - f[i]
        n = np.array([-e[1], e[0]]) / max(np.linalg.norm(e), 1e-12)
        return -n if n @ (f[k] - f[i]) > 0 else n


def _unit(rng: np.random.Generator) -> np.ndarray:
    a = rng.uniform(0, 2 * np.pi)
    return np.array([math.cos(a), math.sin(a)])
