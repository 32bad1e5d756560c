"""The Kinect-like sensor model and the observation encoding."""

from __future__ import annotations

import numpy as np
import pytest

from analytic import Camera
from analytic.frames import height_above_table
from cage_env.sensor import SensorConfig, apply_sensor_noise, encode_height_uint8


def test_ideal_sensor_is_the_identity():
    z = np.random.default_rng(0).uniform(0.4, 0.6, (16, 16)).astype(np.float32)
    out = apply_sensor_noise(z, SensorConfig.preset("none"), np.random.default_rng(1))
    assert np.array_equal(out, z) and out.dtype == np.float32
    assert SensorConfig.preset("none").is_ideal and SensorConfig.preset("none").tilt_max_rad == 0


def test_noise_grows_with_depth_as_the_kinect_model(rng):
    cfg = SensorConfig(quantise=False, edge_dropout_prob=0, random_dropout_prob=0)
    for z0 in (0.5, 1.0, 2.0):
        z = np.full((200, 200), z0, np.float32)
        noisy = apply_sensor_noise(z, cfg, rng)
        expected = 0.0012 + 0.0019 * (z0 - 0.4) ** 2
        assert np.std(noisy - z0) == pytest.approx(expected, rel=0.03)
        assert abs(np.mean(noisy - z0)) < 3 * expected / 200


def test_disparity_quantisation_step_grows_as_z_squared():
    cfg = SensorConfig(depth_noise=False, edge_dropout_prob=0, random_dropout_prob=0)
    z = np.linspace(0.49, 0.51, 2001).astype(np.float32)[None, :]
    levels = np.unique(apply_sensor_noise(z, cfg, np.random.default_rng(0)))
    step = np.median(np.diff(levels))
    assert step == pytest.approx(0.5**2 * 0.125 / (580 * 0.075), rel=0.05)  # about 0.72 mm
    z = np.linspace(0.99, 1.01, 2001).astype(np.float32)[None, :]
    step1 = np.median(np.diff(np.unique(apply_sensor_noise(z, cfg, np.random.default_rng(0)))))
    assert step1 == pytest.approx(4 * step, rel=0.05)


def test_dropouts_happen_at_depth_edges():
    z = np.full((64, 64), 0.5, np.float32)
    z[20:44, 20:44] = 0.45  # a 5 cm step: its rim is an edge
    cfg = SensorConfig(
        depth_noise=False, quantise=False, edge_dropout_prob=1.0, random_dropout_prob=0.0
    )
    out = apply_sensor_noise(z, cfg, np.random.default_rng(0))
    dropped = out == 0
    assert dropped[19, 30] and dropped[20, 30] and dropped[43, 30] and dropped[44, 30]
    assert not dropped[30, 30] and not dropped[5, 5]
    # Both sides of the four rims: 96 outside, 92 inside (the inner corners sit on two rims).
    assert dropped.sum() == 96 + 92
    half = SensorConfig(
        depth_noise=False, quantise=False, edge_dropout_prob=0.5, random_dropout_prob=0.0
    )
    frac = (apply_sensor_noise(z, half, np.random.default_rng(1)) == 0).sum() / dropped.sum()
    assert 0.35 < frac < 0.65


def test_noise_is_reproducible_from_the_generator():
    z = np.full((32, 32), 0.5, np.float32)
    cfg = SensorConfig()
    a = apply_sensor_noise(z, cfg, np.random.default_rng(5))
    b = apply_sensor_noise(z, cfg, np.random.default_rng(5))
    assert np.array_equal(a, b)


def test_camera_jitter_is_within_bounds(rng):
    cfg = SensorConfig(tilt_max_rad=np.deg2rad(3), height_jitter_m=0.01)
    draws = np.array([cfg.sample_camera_jitter(rng) for _ in range(500)])
    assert np.all(np.abs(draws[:, :2]) <= np.deg2rad(3)) and np.all(np.abs(draws[:, 2]) <= 0.01)
    assert np.abs(draws[:, :2]).max() > np.deg2rad(2.5)


def test_height_encoding_is_linear_and_clipped():
    h = np.array([-0.01, 0.0, 0.0005, 0.06375, 0.1275, 0.2], np.float32)
    assert encode_height_uint8(h, (0.0, 0.1275)).tolist() == [0, 0, 1, 128, 255, 255]
    cam = Camera(2, 1, 1e6, 1e6, 1.0, 0.5, np.diag([1.0, -1.0, -1.0]), [0.0, 0.0, 0.5])
    depth = np.array([[0.45, 0.0]], np.float32)  # 0 = missing reading: the table, for the env
    assert height_above_table(depth, cam, missing=0.0)[0].tolist() == pytest.approx([0.05, 0.0])


def test_bad_configuration_is_rejected():
    with pytest.raises(ValueError, match="edge_dropout_prob"):
        SensorConfig(edge_dropout_prob=1.5)
    with pytest.raises(ValueError, match="sigma_base_m"):
        SensorConfig(sigma_base_m=-1.0)
    with pytest.raises(ValueError, match="kinect"):
        SensorConfig.preset("realsense")
    with pytest.raises(ValueError, match="tilt"):
        SensorConfig(tilt_max_rad=1.0)
