"""Tests of analytic.perception on depth maps ray-cast from known prisms.

The renderer below casts every pixel-centre ray of a :class:`Camera` against vertical prisms
(convex polygon footprint, flat top, vertical side walls) standing on the table, and takes the
nearest hit, so a tilted camera sees side walls and touching objects occlude each other exactly
as MuJoCo would render them. The Kinect model adds depth-dependent Gaussian noise, disparity
quantisation and random missing pixels (NaN and 0).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from analytic.camera import Camera
from analytic.perception import (
    Segment,
    extract_boundary,
    height_above_table,
    k_curve_normals,
    segment_objects,
)

# --------------------------------------------------------------------------- rendering helpers


def regular_polygon(n: int, radius_m: float, centre=(0.0, 0.0), phase_rad: float = 0.0):
    """(n, 2) CCW regular polygon, metres."""
    t = phase_rad + 2 * np.pi * np.arange(n) / n
    return np.stack([centre[0] + radius_m * np.cos(t), centre[1] + radius_m * np.sin(t)], axis=1)


def render_depth(camera: Camera, prisms) -> np.ndarray:
    """(H, W) exact z-depth (metres) of the table and prisms ``[(polygon (n,2) CCW, h_m)]``."""
    u, v = camera.pixel_centres()
    d = camera.rays(u, v) @ camera.rotation.T  # (H, W, 3); unit camera z, so s is z-depth
    o = camera.position
    t0 = camera.table_height_m
    best = (t0 - o[2]) / d[..., 2]
    best = np.where(best > 0, best, np.inf)
    dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
    for poly, h in prisms:
        poly = np.asarray(poly, dtype=float)
        # top face z = t0 + h, inside the convex polygon
        s = (t0 + h - o[2]) / dz
        x, y = o[0] + s * dx, o[1] + s * dy
        inside = s > 0
        for p, q in zip(poly, np.roll(poly, -1, axis=0), strict=True):
            inside &= (q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0]) >= 0
        best = np.where(inside & (s < best), s, best)
        # side walls: vertical rectangles over each edge, from the table to the top
        for p, q in zip(poly, np.roll(poly, -1, axis=0), strict=True):
            e = q - p
            denom = dx * e[1] - dy * e[0]
            with np.errstate(divide="ignore", invalid="ignore"):
                wx, wy = p[0] - o[0], p[1] - o[1]
                s = (wx * e[1] - wy * e[0]) / denom
                t = (wx * dy - wy * dx) / denom
            z = o[2] + s * dz
            hit = (s > 0) & (t >= 0) & (t <= 1) & (z >= t0) & (z <= t0 + h)
            best = np.where(hit & (s < best), s, best)
    return np.where(np.isfinite(best), best, np.nan)


def kinect_noise(
    depth: np.ndarray, rng: np.random.Generator, sigma_m: float = 0.002, missing: float = 0.05
) -> np.ndarray:
    """Kinect-like depth: sigma(z) = sigma_m (z / 0.5 m)^2, disparity quantisation, dropouts."""
    z = depth + rng.normal(size=depth.shape) * sigma_m * (depth / 0.5) ** 2
    step = z**2 / 348.0  # (metres) Kinect v1 disparity step: z^2 / (8 f b), f 580 px, b 7.5 cm
    z = np.round(z / step) * step
    drop = rng.random(depth.shape) < missing
    z[drop] = np.where(rng.random(int(drop.sum())) < 0.5, np.nan, 0.0)
    return z


def pixel_size_m(camera: Camera) -> float:
    """Size (metres) of a pixel on the table at the image centre."""
    return float((camera.position[2] - camera.table_height_m) / camera.fx)


def dist_to_polygon_boundary(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """(m,) distance (metres) from each point to the closed polygon's boundary."""
    p = np.asarray(points)[:, None, :]
    a = poly[None, :, :]
    e = np.roll(poly, -1, axis=0)[None] - a
    t = np.clip(np.sum((p - a) * e, axis=-1) / np.sum(e * e, axis=-1), 0.0, 1.0)
    return np.min(np.linalg.norm(p - (a + t[..., None] * e), axis=-1), axis=1)


def errors_px(boundary: np.ndarray, poly: np.ndarray, camera: Camera) -> tuple[float, float]:
    """(max distance boundary -> true outline, max distance true outline -> boundary) in pixels.

    The second (the other half of the Hausdorff distance) checks that the whole outline was
    recovered, not only a part of it.
    """
    px = pixel_size_m(camera)
    fwd = dist_to_polygon_boundary(boundary, poly).max() / px
    t = np.linspace(0, 1, 50, endpoint=False)[:, None, None]
    dense = (poly[None] + t * (np.roll(poly, -1, axis=0)[None] - poly[None])).reshape(-1, 2)
    back = dist_to_polygon_boundary(dense, boundary).max() / px
    return float(fwd), float(back)


def min_interior_angle(poly: np.ndarray) -> float:
    """Smallest interior angle (radians) of a convex polygon."""
    a = np.roll(poly, 1, axis=0) - poly
    b = np.roll(poly, -1, axis=0) - poly
    cos = np.sum(a * b, axis=1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
    return float(np.arccos(np.clip(cos, -1, 1)).min())


def signed_area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def look_down(width=200, tilt_deg=(0.0, 0.0), height_m=0.5, target_xy=(0.0, 0.0)) -> Camera:
    return Camera.look_down(
        width=width,
        height=width,
        fov_y_rad=np.deg2rad(45.0),
        height_m=height_m,
        target_xy=target_xy,
        tilt_x_rad=np.deg2rad(tilt_deg[0]),
        tilt_y_rad=np.deg2rad(tilt_deg[1]),
    )


PENTAGON = np.array([[-0.05, -0.03], [0.03, -0.045], [0.06, 0.01], [0.02, 0.05], [-0.04, 0.035]])
BOX = np.array([[-0.06, -0.04], [0.0, -0.04], [0.0, 0.04], [-0.06, 0.04]])  # touches QUAD at x=0
QUAD = np.array([[0.0, -0.035], [0.07, -0.03], [0.08, 0.02], [0.0, 0.035]])


class PrismDraw(NamedTuple):
    """One draw of the random-prism property: the prism, the camera and the noisy depth."""

    polygon: np.ndarray  # (n, 2) CCW footprint, world metres
    height_m: float
    camera: Camera
    depth: np.ndarray  # (H, W) Kinect-like z-depth, metres
    noise_m: float  # the noise's standard deviation at 0.5 m (metres)


class PrismCheck(NamedTuple):
    """What the property checks of one draw (pixels at the image centre, metres)."""

    segments: int
    fwd_px: float  # farthest perceived point from the true outline
    back_px: float  # farthest true outline point from the perceived outline
    back_bound_px: float  # the bound on back_px: 2, or more for a sharp corner
    height_error_m: float  # perceived top height minus the true one


def draw_random_prism(seed: int, width: int, tilt_x: float, tilt_y: float) -> PrismDraw | None:
    """A random convex prism 1-5 cm tall under 1-3 mm (at 0.5 m) of Kinect-like noise, seen from
    0.45-0.6 m by a camera tilted ``tilt_x, tilt_y`` degrees; None where the draw is outside
    what the property claims (less than 5 cm across, or not wholly in view)."""
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(12, 2)) * [0.04, 0.025]
    pts = pts @ np.array([[np.cos(1.0), -np.sin(1.0)], [np.sin(1.0), np.cos(1.0)]])
    poly = pts[ConvexHull(pts).vertices] + rng.uniform(-0.05, 0.05, 2)
    # The env's objects are at least 5 cm across. Below that, 3 mm depth noise notches the
    # grown region of a 2 cm prism by more than two pixels at 200 px (seed 170662), which
    # is outside what the bound claims.
    if np.max(np.linalg.norm(poly[:, None] - poly[None], axis=-1)) < 0.05:
        return None
    cam = look_down(width, (tilt_x, tilt_y), height_m=float(rng.uniform(0.45, 0.6)))
    h = float(rng.uniform(0.01, 0.05))
    # The whole prism in view, 2 pixels from the border: a cut object's outline follows the
    # border (test_object_cut_by_the_image_border), so its back error is not what this claims.
    corners = np.vstack(
        [np.column_stack([poly, np.full(len(poly), cam.table_height_m + z)]) for z in (0.0, h)]
    )
    u, v, _ = cam.project(corners)
    if min(u.min(), v.min(), cam.width - u.max(), cam.height - v.max()) < 2.0:
        return None
    sigma = float(rng.uniform(0.001, 0.003))
    depth = kinect_noise(render_depth(cam, [(poly, h)]), rng, sigma)
    return PrismDraw(poly, h, cam, depth, sigma)


def check_random_prism(draw: PrismDraw, subpixel: bool = False) -> PrismCheck:
    """Perceive ``draw`` with :func:`segment_objects` (crack or sub-pixel outline) and measure
    what the property bounds."""
    segs = segment_objects(draw.depth, draw.camera, subpixel=subpixel)
    if len(segs) != 1:
        return PrismCheck(len(segs), np.inf, np.inf, 2.0, np.inf)
    fwd, back = errors_px(segs[0].boundary, draw.polygon, draw.camera)
    # the filter and the pixel grid blunt sharp corners: allow for the sharpest one
    bound = max(2.0, 1.5 / np.sin(0.5 * min_interior_angle(draw.polygon)))
    return PrismCheck(1, fwd, back, bound, segs[0].height_m - draw.height_m)


# --------------------------------------------------------------------------- height map


def test_height_above_table_sees_table_top_and_missing():
    cam = look_down(64, tilt_deg=(4.0, -3.0))
    depth = render_depth(cam, [(PENTAGON, 0.03)])
    depth[0, 0], depth[0, 1], depth[0, 2] = np.nan, 0.0, -1.0
    h = height_above_table(depth, cam)
    assert h.shape == (64, 64)
    assert np.all(np.isnan(h[0, :3]))
    ok = np.isfinite(h)
    assert np.all((np.abs(h[ok]) < 1e-9) | (h[ok] <= 0.03 + 1e-9))  # table, walls or top
    assert np.sum(np.abs(h[ok] - 0.03) < 1e-9) > 100  # the top is seen


@settings(max_examples=60, deadline=None)
@given(
    tilt_x=st.floats(-85.0, 85.0),
    tilt_y=st.floats(-85.0, 85.0),
    fov=st.floats(10.0, 120.0),
    table=st.floats(-0.2, 0.2),
    above=st.floats(0.05, 2.0),
    width=st.integers(1, 40),
    height=st.integers(1, 40),
)
def test_farthest_table_depth_is_the_largest_depth_over_a_dense_grid(
    tilt_x, tilt_y, fov, table, above, width, height
):
    """The corner bound against brute force: the depth at which a 201 x 201 grid of points
    over the whole image (edges and corners included) sees the table. Where every point's ray
    meets the table the bound is their maximum, reached at a corner; where one misses it the
    bound is +inf."""
    cam = Camera.look_down(
        width=width,
        height=height,
        fov_y_rad=np.deg2rad(fov),
        tilt_x_rad=np.deg2rad(tilt_x),
        tilt_y_rad=np.deg2rad(tilt_y),
        table_height_m=table,
        height_m=above,  # the camera's height above the table
    )
    u, v = np.meshgrid(np.linspace(0, width, 201), np.linspace(0, height, 201))
    dense = cam.depth_of_table(u, v)  # nan where a ray misses the table
    bound = cam.farthest_table_depth()
    if np.all(dense > 0):
        assert bound == pytest.approx(float(dense.max()), rel=1e-12)
    else:
        assert bound == np.inf


# --------------------------------------------------------------------------- one object


@pytest.mark.parametrize(
    ("width", "tilt_deg", "target_xy"),
    [
        (64, (0.0, 0.0), (0.0, 0.0)),
        (64, (5.0, -5.0), (0.03, 0.0)),
        (200, (0.0, 0.0), (0.02, -0.01)),
        (200, (5.0, 0.0), (0.06, 0.1)),
        (200, (-3.0, 5.0), (-0.05, -0.1)),
        (480, (0.0, 5.0), (0.0, 0.0)),
        (480, (5.0, 5.0), (0.06, 0.1)),
    ],
)
@pytest.mark.parametrize("sigma_m", [0.0, 0.003])
def test_boundary_within_two_pixels_of_the_true_outline(width, tilt_deg, target_xy, sigma_m):
    cam = look_down(width, tilt_deg, target_xy=target_xy)
    depth = render_depth(cam, [(PENTAGON, 0.03)])
    if sigma_m:
        depth = kinect_noise(depth, np.random.default_rng(width), sigma_m, missing=0.05)
    [seg] = segment_objects(depth, cam)
    fwd, back = errors_px(seg.boundary, PENTAGON, cam)
    assert fwd <= 2.0 and back <= 2.0, (fwd, back)
    assert abs(seg.height_m - 0.03) < 0.001
    # conventions: CCW, not closed, one inside pixel per point, inside the mask
    assert signed_area(seg.boundary) > 0
    assert not np.allclose(seg.boundary[0], seg.boundary[-1])
    assert seg.pixels.shape == seg.boundary.shape and seg.pixels.dtype.kind == "i"
    assert np.all(seg.mask[seg.pixels[:, 0], seg.pixels[:, 1]])
    assert seg.mask[seg.peak_pixel]
    perimeter = np.sum(np.linalg.norm(np.roll(PENTAGON, -1, axis=0) - PENTAGON, axis=1))
    area_err = abs(signed_area(seg.boundary) - signed_area(PENTAGON))
    assert area_err < 0.75 * perimeter * pixel_size_m(cam)  # a band under a pixel wide


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    width=st.sampled_from([64, 128, 200]),
    tilt_x=st.floats(-5.0, 5.0),
    tilt_y=st.floats(-5.0, 5.0),
)
# Two draws that failed before the interior top and the rim closing (analytic.perception):
# a 65-pixel top at 64 px read 1.54 mm low (the 3 x 3 median filter mixing the rim with the
# table), and a 12 mm prism under 2.9 mm of noise at 200 px had a notch 2.24 px deep.
@example(seed=19015384, width=64, tilt_x=0.0, tilt_y=0.0)
@example(seed=96, width=200, tilt_x=1.0, tilt_y=0.0)
def test_random_convex_prisms_within_two_pixels(seed, width, tilt_x, tilt_y):
    draw = draw_random_prism(seed, width, tilt_x, tilt_y)
    assume(draw is not None)
    check = check_random_prism(draw)
    assert check.segments == 1
    assert check.fwd_px <= 2.0
    assert check.back_px <= check.back_bound_px
    assert abs(check.height_error_m) < 0.0015


def test_noise_free_top_view_is_within_a_pixel():
    cam = look_down(200)
    for poly in (PENTAGON, regular_polygon(3, 0.05, phase_rad=0.3), regular_polygon(40, 0.04)):
        fwd, back = errors_px(extract_boundary(render_depth(cam, [(poly, 0.02)]), cam), poly, cam)
        assert fwd <= 1.0 and back <= 1.5, (fwd, back)


def test_raised_table_and_off_centre_target():
    cam = Camera.look_down(
        width=160,
        height=120,
        fov_y_rad=np.deg2rad(50.0),
        height_m=0.6,
        target_xy=(0.3, -0.2),
        tilt_x_rad=np.deg2rad(-4.0),
        tilt_y_rad=np.deg2rad(2.0),
        table_height_m=0.75,
    )
    poly = PENTAGON + [0.32, -0.21]
    depth = kinect_noise(render_depth(cam, [(poly, 0.025)]), np.random.default_rng(4), 0.002)
    h = height_above_table(depth, cam)
    assert abs(np.nanmedian(h) - 0.0) < 0.002  # mostly table
    [seg] = segment_objects(depth, cam)
    assert abs(seg.height_m - 0.025) < 0.001
    assert max(errors_px(seg.boundary, poly, cam)) <= 2.0


def test_dropout_hole_does_not_split_the_object():
    cam = look_down(200)
    depth = render_depth(cam, [(PENTAGON, 0.03)])
    depth[95:108, 90:101] = np.nan  # a 13 x 11 pixel hole in the middle of the top
    depth[110:114, 90:115] = 0.0  # and a dropout stripe across it
    [seg] = segment_objects(depth, cam)
    assert seg.mask[100, 95] and seg.mask[112, 100]
    assert max(errors_px(seg.boundary, PENTAGON, cam)) <= 1.5


def test_notch_in_the_rim_is_filled():
    # Two neighbouring rim pixels of the top read as far as the table (noise, a bad return):
    # their filtered heights fall outside the growth's tolerance, and the region has a notch.
    # Off the optical axis (the box's right rim 8 cm from it), so that a filled-in pixel
    # back-projected at its own (noisy, low) height instead of the top's would move outward.
    box = BOX + [0.08, 0.0]
    cam = look_down(200)
    depth = render_depth(cam, [(box, 0.03)])
    [clean] = segment_objects(depth, cam)
    last = np.array([np.flatnonzero(row)[-1] if row.any() else -1 for row in clean.mask])
    # two rows in the middle of a straight vertical run of the right-hand rim, 4 rows long
    r = next(i for i in range(1, len(last) - 3) if last[i - 1] == last[i + 2] == last[i] > 0)
    c = int(last[r])
    assert last[r + 1] == c
    depth[r : r + 2, c] = cam.depth_of_table(np.array([c + 0.5] * 2), np.array([r + 0.5, r + 1.5]))
    [seg] = segment_objects(depth, cam)
    assert seg.mask[r, c] and seg.mask[r + 1, c]
    assert np.array_equal(seg.mask, clean.mask)
    assert max(errors_px(seg.boundary, box, cam)) <= 1.0


def test_top_height_is_not_biased_by_the_rim_at_64_pixels():
    # At 64 px a third of this 94-pixel top is rim, where the 3 x 3 median filter mixes the top
    # with the table: the median of the filtered heights read it 0.41 mm low on average.
    cam = look_down(64)
    poly, h = regular_polygon(5, 0.04), 0.02
    clean = render_depth(cam, [(poly, h)])
    err = [
        segment_objects(kinect_noise(clean, np.random.default_rng(s), 0.003), cam)[0].height_m - h
        for s in range(200)
    ]
    assert abs(np.mean(err)) < 0.15e-3  # the mean's standard error is 0.03 mm


def test_object_cut_by_the_image_border():
    cam = look_down(200)
    poly = PENTAGON + [0.17, 0.0]  # its right part (x > 0.207 m on the table) out of view
    depth = kinect_noise(render_depth(cam, [(poly, 0.03)]), np.random.default_rng(3), 0.002)
    [seg] = segment_objects(depth, cam)
    on_border = seg.pixels[:, 1] == cam.width - 1
    assert on_border.sum() > 10
    px = pixel_size_m(cam)
    # off the border, the outline is the object's
    assert dist_to_polygon_boundary(seg.boundary[~on_border], poly).max() <= 2.0 * px
    # and all of the object's outline in view is recovered
    t = np.linspace(0, 1, 50, endpoint=False)[:, None, None]
    dense = (poly[None] + t * (np.roll(poly, -1, axis=0)[None] - poly[None])).reshape(-1, 2)
    u, _, _ = cam.project(np.column_stack([dense, np.full(len(dense), cam.table_height_m + 0.03)]))
    seen = dense[u <= cam.width - 2]
    assert dist_to_polygon_boundary(seen, seg.boundary).max() <= 2.0 * px


# --------------------------------------------------------------------------- several objects


@pytest.mark.parametrize(
    ("width", "tilt_deg", "target_xy"),
    [
        (64, (0.0, 0.0), (0.0, 0.0)),
        (200, (5.0, 0.0), (0.0, 0.0)),
        (200, (-5.0, -5.0), (0.06, 0.1)),
        (200, (3.0, 4.0), (-0.07, -0.07)),
        (480, (0.0, -5.0), (0.0, 0.0)),
        (480, (5.0, 5.0), (0.06, 0.1)),
        (480, (-1.0, -4.5), (0.06, -0.04)),
        (480, (0.5, 4.6), (-0.075, -0.075)),
    ],
)
def test_touching_objects_are_picked_highest_first(width, tilt_deg, target_xy):
    cam = look_down(width, tilt_deg, target_xy=target_xy)
    depth = render_depth(cam, [(QUAD, 0.02), (BOX, 0.04)])
    depth = kinect_noise(depth, np.random.default_rng(7), 0.003, missing=0.05)
    segs = segment_objects(depth, cam)
    assert [round(s.height_m, 2) for s in segs] == [0.04, 0.02]
    assert max(errors_px(segs[0].boundary, BOX, cam)) <= 2.0
    # Seen from the higher object's side, a strip of the lower one along the shared edge is
    # hidden (the boundary follows what is visible); and at the ends of the shared edge the
    # higher object's wall at the lower one's top height is indistinguishable from the lower top.
    hidden_px = max(0.0, -cam.position[0]) * (0.04 - 0.02) / (cam.position[2] - 0.02)
    hidden_px /= pixel_size_m(cam)
    assert max(errors_px(segs[1].boundary, QUAD, cam)) <= 3.5 + hidden_px
    assert not np.any(segs[0].mask & segs[1].mask)


def test_stacked_objects_lower_one_keeps_its_full_outline():
    cam = look_down(200, (3.0, 2.0))
    small = regular_polygon(4, 0.025, centre=(0.01, 0.0), phase_rad=0.4)
    big = regular_polygon(6, 0.07)
    depth = render_depth(cam, [(big, 0.015)])
    depth = np.minimum(depth, render_depth(cam, [(small, 0.04)]))  # small box on top
    segs = segment_objects(depth, cam)
    assert [round(s.height_m, 3) for s in segs] == [0.04, 0.015]
    assert max(errors_px(segs[0].boundary, small, cam)) <= 2.0
    assert max(errors_px(segs[1].boundary, big, cam)) <= 2.0


def test_separate_objects_max_objects_and_order():
    cam = look_down(200)
    prisms = [
        (regular_polygon(5, 0.03, centre=(-0.1, 0.05)), 0.02),
        (regular_polygon(3, 0.03, centre=(0.08, 0.08)), 0.05),
        (regular_polygon(8, 0.03, centre=(0.0, -0.1)), 0.035),
    ]
    depth = kinect_noise(render_depth(cam, prisms), np.random.default_rng(3), 0.002)
    segs = segment_objects(depth, cam)
    assert [round(s.height_m, 3) for s in segs] == [0.05, 0.035, 0.02]
    for seg, (poly, _) in zip(segs, [prisms[1], prisms[2], prisms[0]], strict=True):
        assert max(errors_px(seg.boundary, poly, cam)) <= 2.0
    # the last pick allowed skips what only a later pick would read (the prism's explained
    # pixels): the objects picked are the same, bitwise, with and without subpixel outlines
    for sub in (False, True):
        every = segment_objects(depth, cam, subpixel=sub)
        for k in (1, 2):
            first = segment_objects(depth, cam, max_objects=k, subpixel=sub)
            assert len(first) == k
            for a, b in zip(first, every[:k], strict=True):
                assert np.array_equal(a.boundary, b.boundary)
                assert np.array_equal(a.pixels, b.pixels) and np.array_equal(a.mask, b.mask)
                assert (a.height_m, a.peak_pixel) == (b.height_m, b.peak_pixel)
    assert segment_objects(depth, cam, max_objects=0) == []


# --------------------------------------------------------------------------- bad input


def test_empty_table_and_all_missing_give_no_segment():
    cam = look_down(200, (4.0, 4.0))
    table = kinect_noise(render_depth(cam, []), np.random.default_rng(0), 0.003, missing=0.05)
    assert segment_objects(table, cam) == []
    assert segment_objects(np.full((200, 200), np.nan), cam) == []
    assert segment_objects(np.zeros((200, 200)), cam) == []
    with pytest.raises(ValueError, match="no object"):
        extract_boundary(table, cam)
    with pytest.raises(ValueError, match="no object"):
        extract_boundary(np.full((200, 200), np.nan), cam)


@pytest.mark.parametrize(
    ("depth", "match"),
    [
        (np.zeros((0, 0)), "empty"),
        (np.zeros((64,)), "2-D"),
        (np.zeros((64, 64, 1)), "2-D"),
        (np.zeros((64, 63)), "does not match"),
        ([["a"]], "floating-point array of metres, got dtype <U1"),
        (np.full((64, 64), 500, np.uint16), "millimetres\\? divide by 1000"),
        (np.zeros((64, 64), bool), "floating-point array of metres, got dtype bool"),
        # a float map in millimetres: the table 500 "m" away where the camera sees it at 0.5
        (np.full((64, 64), 500.0), "median reading is 500, more than 100 times the 0.5 m"),
        (np.full((64, 64), "0.5", object), "metres, got an object array"),  # was parsed
    ],
)
def test_bad_depth_raises(depth, match):
    cam = look_down(64)
    for fn in (segment_objects, extract_boundary, height_above_table):
        with pytest.raises(ValueError, match=match):
            fn(depth, cam)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"min_height_m": 0.0},
        {"min_height_m": np.nan},
        {"continuity_m": -0.001},
        {"min_pixels": 0},
        {"min_pixels": 2.5},
        {"max_objects": -1},
        {"smooth": 2},
        {"smooth": 131},  # wider than twice the 64 px image (1001 asked numpy for 30 GiB)
        {"smooth": 0},
    ],
)
def test_bad_parameters_raise(kwargs):
    cam = look_down(64)
    with pytest.raises(ValueError):
        segment_objects(render_depth(cam, [(PENTAGON, 0.03)]), cam, **kwargs)


def test_camera_must_be_a_camera():
    with pytest.raises(ValueError, match="Camera"):
        segment_objects(np.zeros((4, 4)), object())


def test_segment_is_frozen_and_read_only():
    cam = look_down(64)
    [seg] = segment_objects(render_depth(cam, [(PENTAGON, 0.03)]), cam)
    assert isinstance(seg, Segment)
    with pytest.raises(AttributeError):
        seg.height_m = 1.0
    for a in (seg.boundary, seg.pixels, seg.mask):
        with pytest.raises(ValueError):
            a[0] = 0


# --------------------------------------------------------------------------- K-curve normals


def _dense_polygon(poly: np.ndarray, per_edge: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points on the polygon's edges, their true outward normals, and index along the edge."""
    t = np.arange(per_edge)[:, None] / per_edge
    nxt = np.roll(poly, -1, axis=0)
    pts = np.concatenate([a + t * (b - a) for a, b in zip(poly, nxt, strict=True)])
    e = nxt - poly
    nrm = np.stack([e[:, 1], -e[:, 0]], axis=1) / np.linalg.norm(e, axis=1, keepdims=True)
    return pts, np.repeat(nrm, per_edge, axis=0), np.tile(np.arange(per_edge), len(poly))


@pytest.mark.parametrize("k", [1, 2, 5, 12])
def test_k_curve_normals_of_a_dense_regular_polygon(k):
    poly = regular_polygon(6, 0.05, phase_rad=0.2)
    pts, true, idx = _dense_polygon(poly, 60)
    n = k_curve_normals(pts, k)
    assert n.shape == pts.shape
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
    away = (idx > k) & (idx < 60 - k)  # K-curves that do not reach a corner: exact
    assert np.allclose(n[away], true[away], atol=1e-9)
    ang = np.degrees(np.arccos(np.clip(np.sum(n * true, axis=1), -1, 1)))
    assert ang.max() <= 30.0 + 1e-9  # at worst half the hexagon's 60 degree turn at a corner
    assert np.all(np.sum(n * pts, axis=1) > 0)  # outward everywhere
    assert np.allclose(k_curve_normals(pts[::-1], k), n[::-1])  # clockwise input: same normals


def test_k_curve_normals_of_a_perceived_boundary():
    cam = look_down(480, (3.0, -4.0))
    depth = kinect_noise(render_depth(cam, [(PENTAGON, 0.03)]), np.random.default_rng(1), 0.002)
    b = extract_boundary(depth, cam)
    n = k_curve_normals(b, k=5)
    # true normal of the nearest edge, for points at least 5 mm from every corner
    d = dist_to_polygon_boundary(b, PENTAGON)
    nxt = np.roll(PENTAGON, -1, axis=0)
    e = nxt - PENTAGON
    a = b[:, None] - PENTAGON[None]
    t = np.clip(np.sum(a * e, axis=-1) / np.sum(e * e, axis=-1), 0, 1)
    edge = np.argmin(np.linalg.norm(a - t[..., None] * e, axis=-1), axis=1)
    true = np.stack([e[edge, 1], -e[edge, 0]], axis=1) / np.linalg.norm(e[edge], axis=1)[:, None]
    corner = np.min(np.linalg.norm(b[:, None] - PENTAGON[None], axis=-1), axis=1)
    away = corner > 0.005
    ang = np.degrees(np.arccos(np.clip(np.sum(n * true, axis=1), -1, 1)))
    assert np.all(d < 0.003)
    assert np.percentile(ang[away], 90) < 10.0 and ang[away].max() < 20.0, ang[away].max()
    assert np.all(np.sum(n * (b - b.mean(axis=0)), axis=1) > 0)


@pytest.mark.parametrize(
    ("boundary", "k", "match"),
    [
        (np.zeros((5, 3)), 1, r"\([nN], 2\)"),
        (np.zeros((2, 2)), 1, "at least 3"),
        ([[0, 0], [1, 0], [np.nan, 1]], 1, "NaN"),
        (regular_polygon(10, 1.0), 0, "k must"),
        (regular_polygon(10, 1.0), 5, "k must"),
        (regular_polygon(10, 1.0), 2.0, "k must"),
        ([[0, 0], [1, 1], [2, 2], [3, 3]], 1, "no area"),
    ],
)
def test_k_curve_normals_bad_input(boundary, k, match):
    with pytest.raises(ValueError, match=match):
        k_curve_normals(boundary, k)


# --------------------------------------------------------------------------- speed


def test_480_pixel_segment_finds_both_objects():
    # (Its speed is a benchmark's matter, not a test's: a wall-clock assert fails on a loaded
    # machine.)
    cam = look_down(480, (2.0, 3.0))
    depth = kinect_noise(render_depth(cam, [(QUAD, 0.02), (BOX, 0.04)]), np.random.default_rng(2))
    segs = segment_objects(depth, cam)
    assert len(segs) == 2
    assert 350 <= len(segs[0].boundary) <= 800  # the paper's boundary clouds had 347-757 points
