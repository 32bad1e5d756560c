"""A Kinect-like depth sensor model on top of MuJoCo's exact depth, and the observation encoding.

Noise model (:class:`SensorConfig`, applied by :func:`apply_sensor_noise`), in this order, to
the z-depth ``z`` (metres) that MuJoCo renders:

1. **Edge dropouts.** A pixel whose depth differs from one of its four neighbours by more than
   ``edge_threshold_m`` lies on a depth edge; it returns no reading with probability
   ``edge_dropout_prob``. Any pixel also drops out with probability ``random_dropout_prob``.
   A missing reading is ``0.0`` m (the Kinect convention).
2. **Depth-dependent Gaussian noise**, standard deviation
   ``sigma(z) = sigma_base_m + sigma_quad_per_m * (z - sigma_ref_m) ** 2``
   (Nguyen, Izadi and Lovell 2012, axial noise of the Kinect v1: 1.2 mm + 1.9 mm/m^2 (z - 0.4 m)^2).
3. **Disparity quantisation.** The Kinect measures disparity ``d = f b / z`` in steps of
   ``disparity_step_px`` (1/8 pixel, f = 580 px, b = 7.5 cm), so the depth step grows as
   ``z^2``: 0.7 mm at 0.5 m.

The "hand-held" camera: every episode the camera is tilted about its own x and y axes by
angles drawn uniformly from ``[-tilt_max_rad, tilt_max_rad]``, and raised by
``U(-height_jitter_m, height_jitter_m)``.

Observation encoding (:func:`encode_height_uint8`): the height above the table of the point
each pixel sees, ``h = (world z of the back-projected pixel) - table height``, computed with the
episode's true camera (:func:`analytic.frames.height_above_table` with ``missing=0.0``), is
mapped linearly from ``height_range_m = (lo, hi)`` onto 0..255 (``round(255 (h - lo) / (hi -
lo))``, clipped). Missing readings encode as 0, like the table.

>>> import numpy as np
>>> cfg = SensorConfig.preset("none")
>>> z = np.full((4, 4), 0.5, dtype=np.float32)
>>> bool(np.array_equal(apply_sensor_noise(z, cfg, np.random.default_rng(0)), z))
True
>>> noisy = apply_sensor_noise(z, SensorConfig.preset("kinect"), np.random.default_rng(0))
>>> bool(np.all(np.abs(noisy[noisy > 0] - 0.5) < 0.02))
True
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from analytic.checks import check_flag, is_finite_real

__all__ = ["SensorConfig", "apply_sensor_noise", "encode_height_uint8"]


@dataclass(frozen=True)
class SensorConfig:
    """Parameters of the depth sensor; every length in metres, every angle in radians."""

    depth_noise: bool = True
    sigma_base_m: float = 0.0012  # (metres) axial noise at sigma_ref_m
    sigma_quad_per_m: float = 0.0019  # (metres per metre^2)
    sigma_ref_m: float = 0.4  # (metres)
    quantise: bool = True
    focal_px: float = 580.0  # (pixels) Kinect IR camera focal length, for the disparity model
    baseline_m: float = 0.075  # (metres) projector-camera baseline
    disparity_step_px: float = 0.125  # (pixels)
    edge_threshold_m: float = 0.01  # (metres) depth jump that marks an edge pixel
    edge_dropout_prob: float = 0.5
    random_dropout_prob: float = 0.001
    tilt_max_rad: float = float(np.deg2rad(3.0))  # (radians) per axis, hand-held camera
    height_jitter_m: float = 0.0  # (metres) camera height jitter, hand-held camera

    def __post_init__(self) -> None:
        for name in (
            "sigma_base_m",
            "sigma_quad_per_m",
            "edge_threshold_m",
            "tilt_max_rad",
            "height_jitter_m",
        ):
            v = getattr(self, name)
            if not (is_finite_real(v) and v >= 0):
                raise ValueError(f"SensorConfig.{name} must be finite and >= 0, got {v!r}")
        for name in ("focal_px", "baseline_m", "disparity_step_px", "sigma_ref_m"):
            v = getattr(self, name)
            if not (is_finite_real(v) and v > 0):
                raise ValueError(f"SensorConfig.{name} must be finite and > 0, got {v!r}")
        for name in ("edge_dropout_prob", "random_dropout_prob"):
            v = getattr(self, name)
            if not (is_finite_real(v) and 0.0 <= v <= 1.0):
                raise ValueError(f"SensorConfig.{name} must be in [0, 1], got {v!r}")
        for name in ("depth_noise", "quantise"):  # "no" was truthy and turned the noise on
            check_flag(f"SensorConfig.{name}", getattr(self, name))
        if self.tilt_max_rad >= np.deg2rad(30):
            raise ValueError(f"tilt_max_rad must be below 30 degrees, got {self.tilt_max_rad}")

    @classmethod
    def preset(cls, name: str) -> SensorConfig:
        """``"kinect"`` (the defaults) or ``"none"`` (exact depth, untilted camera)."""
        if name == "kinect":
            return cls()
        if name == "none":
            return cls(
                depth_noise=False,
                quantise=False,
                edge_dropout_prob=0.0,
                random_dropout_prob=0.0,
                tilt_max_rad=0.0,
                height_jitter_m=0.0,
            )
        raise ValueError(f"sensor_noise must be 'kinect', 'none' or a SensorConfig, got {name!r}")

    def with_(self, **changes) -> SensorConfig:
        """A copy with some fields changed."""
        return replace(self, **changes)

    @property
    def is_ideal(self) -> bool:
        return not (
            self.depth_noise or self.quantise or self.edge_dropout_prob or self.random_dropout_prob
        )

    def sample_camera_jitter(self, rng: np.random.Generator) -> tuple[float, float, float]:
        """``(tilt_x_rad, tilt_y_rad, dheight_m)`` of one hand-held capture."""
        tx, ty = rng.uniform(-self.tilt_max_rad, self.tilt_max_rad, size=2)
        dh = rng.uniform(-self.height_jitter_m, self.height_jitter_m)
        return float(tx), float(ty), float(dh)


def _edge_mask(z: np.ndarray, threshold_m: float) -> np.ndarray:
    """``(H, W)`` bool: pixels with a 4-neighbour whose depth differs by more than threshold."""
    m = np.zeros(z.shape, dtype=bool)
    dv = np.abs(np.diff(z, axis=0)) > threshold_m
    dh = np.abs(np.diff(z, axis=1)) > threshold_m
    m[1:] |= dv
    m[:-1] |= dv
    m[:, 1:] |= dh
    m[:, :-1] |= dh
    return m


def apply_sensor_noise(
    depth_m: np.ndarray, cfg: SensorConfig, rng: np.random.Generator
) -> np.ndarray:
    """Noisy copy (float32, metres, 0 = no reading) of an exact ``(H, W)`` z-depth image.

    Draws from ``rng`` only for the enabled effects, in a fixed order.
    """
    z = np.asarray(depth_m, dtype=np.float64)
    out = z.copy()
    drop = None
    if cfg.edge_dropout_prob > 0:
        edges = _edge_mask(z, cfg.edge_threshold_m)
        drop = edges & (rng.random(z.shape) < cfg.edge_dropout_prob)
    if cfg.random_dropout_prob > 0:
        rnd = rng.random(z.shape) < cfg.random_dropout_prob
        drop = rnd if drop is None else (drop | rnd)
    if cfg.depth_noise:
        sigma = cfg.sigma_base_m + cfg.sigma_quad_per_m * (z - cfg.sigma_ref_m) ** 2
        out += sigma * rng.standard_normal(z.shape)
    if cfg.quantise:
        fb = cfg.focal_px * cfg.baseline_m
        disparity = fb / np.maximum(out, 1e-6)
        disparity = np.maximum(np.round(disparity / cfg.disparity_step_px), 1.0)
        out = fb / (disparity * cfg.disparity_step_px)
    if drop is not None:
        out[drop] = 0.0
    return out.astype(np.float32)


def encode_height_uint8(height_m: np.ndarray, height_range_m: tuple[float, float]) -> np.ndarray:
    """Linear map of heights (metres) from ``height_range_m`` onto 0..255, clipped, uint8."""
    lo, hi = height_range_m
    scaled = (np.asarray(height_m, dtype=np.float32) - lo) * (255.0 / (hi - lo))
    return np.clip(np.rint(scaled), 0, 255).astype(np.uint8)
