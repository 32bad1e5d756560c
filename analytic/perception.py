"""Object boundaries from a depth image (the paper's Section III). Its K-curve normals are
geometry, in :mod:`analytic.geometry` (:func:`k_curve_normals` is re-exported here, where the
tests and users import it).

The paper picks objects off a table one at a time from a Kinect depth map: (1) take the peak
pixel of the filtered depth map, (2) grow a region from it, (3) take the region's boundary as
the object's boundary, (4) move the object away and (5) look again. :func:`segment_objects` does
(1)-(3) and, in place of (4)-(5), marks the picked object's pixels as used and looks again at
the same image, so touching or stacked objects come out one by one, highest first.

Frames and units follow :mod:`analytic.camera`: depth is the camera-frame z in metres, pixels
are ``(row, col)`` with the continuous pixel ``(u, v) = (col + 0.5, row + 0.5)`` at a centre,
boundaries are ``(n, 2)`` world ``x, y`` in metres, counter-clockwise, not closed.

The objects are vertical prisms (the environment's convex objects lying on the table): the
footprint equals the top outline, and the top is flat.

Example
-------
>>> import numpy as np
>>> from analytic.camera import Camera
>>> cam = Camera.look_down(width=64, height=64, fov_y_rad=np.deg2rad(45), height_m=0.5)
>>> u, v = cam.pixel_centres()
>>> on_box = np.all(np.abs(cam.intersect_plane(u, v, 0.03)[..., :2]) < 0.04, axis=-1)
>>> depth = np.where(on_box, 0.47, cam.depth_of_table(u, v))  # an 8 cm square box, 3 cm tall
>>> [seg] = segment_objects(depth, cam)
>>> round(seg.height_m, 4), seg.boundary.shape  # 56 pixel edges around a 14 x 14 pixel top
(0.03, (56, 2))
>>> bool(np.all(np.abs(np.abs(seg.boundary).max(axis=0) - 0.04) < 0.006))  # within a pixel
True
>>> segment_objects(cam.depth_of_table(u, v), cam)  # nothing on the table
[]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from analytic import frames
from analytic.camera import Camera
from analytic.checks import check_count, check_flag, check_metres, holds_real_numbers
from analytic.geometry import k_curve_normals, signed_area

__all__ = [
    "Segment",
    "height_above_table",
    "segment_objects",
    "extract_boundary",
    "k_curve_normals",
]

_MIN_HEIGHT_M = 0.004  # (metres) a pixel this far above the table may belong to an object
_CONTINUITY_M = 0.005  # (metres) region growing: largest height difference from the region's top
_MIN_PIXELS = 16  # (pixels) smaller regions are noise, never objects ...
_MIN_AREA_M2 = 1e-4  # (square metres) ... nor are regions covering less table than this
_TABLE_SIGMAS = 4.0  # objects stand at least this many robust sigmas of table noise high
_SMOOTH = 3  # (pixels) side of the NaN-ignoring median filter window
_SUPPRESS_PX = 2  # (pixels) tolerance of the "this pixel sees the picked object" test
_RESTORE_SIGMAS = 2.5  # explained pixels rejoin a region when this close to its flat top ...
_RESTORE_M = 0.001  # (metres) ... in robust sigmas of its heights, or this, whichever is larger
_EIGHT = np.ones((3, 3), dtype=bool)  # 8-connectivity
_NOTCH_PX = 1  # (pixels) a closing by this many 3 x 3 steps fills notches at the rim
_SUBPIXEL_TABLE = 0.25  # subpixel=True: heights below this fraction of the top are table
_SUBPIXEL_MAX_PX = 2.0  # (pixels) subpixel=True: farthest a point moves from its crack point
_NORMAL_SPAN = 3  # (cracks) half-width of the chord giving the outline's normal (subpixel=True)


@dataclass(frozen=True, eq=False)
class Segment:
    """One object picked from a depth image.

    Attributes
    ----------
    boundary : (n, 2) float array
        The object's outline on the table, world ``x, y`` in metres, counter-clockwise, not
        closed. Point ``k`` is the middle of the pixel edge between boundary pixel
        ``pixels[k]`` (inside) and an outside pixel, back-projected onto the plane of the
        object's top (or, where the inside pixel sees a side wall, onto its own height); with
        ``subpixel=True`` the half-height crossing on the line through that edge.
    pixels : (n, 2) int array
        ``(row, col)`` of the inside pixel of each boundary point (a corner pixel appears once
        per exposed edge, so consecutive rows may repeat).
    mask : (H, W) bool array
        The grown region with its holes filled: the pixels inside the traced outline. It
        covers the pixels of any object picked earlier that lies on top of this one.
    height_m : float
        Robust top height above the table (median over the region), metres.
    peak_pixel : (int, int)
        ``(row, col)`` of the peak pixel the region was grown from.
    """

    boundary: np.ndarray
    pixels: np.ndarray
    mask: np.ndarray
    height_m: float
    peak_pixel: tuple[int, int]

    def __repr__(self) -> str:
        return (
            f"Segment(n={len(self.boundary)}, height_m={self.height_m:.4f}, "
            f"peak_pixel={self.peak_pixel}, area_px={int(self.mask.sum())})"
        )


# --------------------------------------------------------------------------- input checks
def _check_depth(depth, camera) -> np.ndarray:
    """Float copy of ``depth`` with every missing value (NaN, inf, <= 0) set to NaN."""
    if not isinstance(camera, Camera):
        raise ValueError(f"camera must be an analytic.camera.Camera, got {type(camera).__name__}")
    raw = np.asarray(depth)
    dtype = raw.dtype
    if dtype.kind not in "fO":  # an integer image is not metres (a Kinect's uint16 is mm)
        hint = " (millimetres? divide by 1000)" if dtype.kind in "iu" else ""
        raise ValueError(f"depth must be a floating-point array of metres, got dtype {dtype}{hint}")
    if not holds_real_numbers(raw):  # text was parsed into metres
        raise ValueError("depth must be a floating-point array of metres, got an object array")
    try:
        d = np.array(depth, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"depth must be a 2-D array of metres: {exc}") from None
    if d.size == 0:
        raise ValueError(
            f"depth is empty (shape {d.shape}); expected ({camera.height}, {camera.width})"
        )
    if d.ndim != 2:
        raise ValueError(f"depth must be a 2-D (H, W) array, got {d.ndim}-D shape {d.shape}")
    if d.shape != (camera.height, camera.width):
        raise ValueError(
            f"depth shape {d.shape} does not match the camera's image size "
            f"({camera.height}, {camera.width})"
        )
    with np.errstate(invalid="ignore"):
        d[~(np.isfinite(d) & (d > 0))] = np.nan
    # every reading is at most the table's depth at its pixel: a map whose median is 100
    # times the table's is not metres (the median only when the cheap maximum is suspect)
    far = camera.farthest_table_depth()
    if float(np.max(d, where=~np.isnan(d), initial=0.0)) > 100.0 * far:
        typical = float(np.nanmedian(d))
        if typical > 100.0 * far:
            raise ValueError(
                f"depth must be metres: its median reading is {typical:g}, more than 100 times "
                f"the {far:.3g} m at which the camera sees the table (millimetres? divide by "
                "1000)"
            )
    return d


# --------------------------------------------------------------------------- public API
def height_above_table(depth: np.ndarray, camera: Camera) -> np.ndarray:
    """Height above the table plane of the point each pixel sees.

    Parameters
    ----------
    depth : (H, W) array
        Camera z-depth in metres; NaN, inf, 0 and negative values mean "missing".
    camera : Camera
        The camera that took it (``(H, W) == (camera.height, camera.width)``).

    Returns
    -------
    (H, W) float array
        Metres above ``camera.table_height_m``; NaN where the depth is missing.

    Examples
    --------
    >>> import numpy as np
    >>> from analytic.camera import Camera
    >>> cam = Camera.look_down(width=4, height=4, height_m=0.5)
    >>> u, v = cam.pixel_centres()
    >>> depth = cam.depth_of_table(u, v) - 0.02
    >>> depth[0, 0] = np.nan
    >>> h = height_above_table(depth, cam)
    >>> bool(np.isnan(h[0, 0])), bool(np.allclose(h[1:], 0.02))
    (True, True)
    >>> height_above_table(np.zeros((3, 3)), cam)
    Traceback (most recent call last):
    ...
    ValueError: depth shape (3, 3) does not match the camera's image size (4, 4)
    """
    return frames.height_above_table(_check_depth(depth, camera), camera)


def segment_objects(
    depth: np.ndarray,
    camera: Camera,
    *,
    min_height_m: float = _MIN_HEIGHT_M,
    continuity_m: float = _CONTINUITY_M,
    min_pixels: int | None = None,
    max_objects: int | None = None,
    smooth: int = _SMOOTH,
    subpixel: bool = False,
) -> list[Segment]:
    """Pick the objects on the table one by one, highest first (the paper's steps (1)-(5)).

    1. Filter the depth map with a ``smooth x smooth`` median that ignores missing pixels (a
       missing pixel with a valid neighbour gets their median), and take the peak: the pixel
       highest above the table among regions of at least ``min_pixels`` pixels higher than
       ``min_height_m``.
    2. Grow a region from it: 8-connected pixels whose filtered height is within
       ``continuity_m`` of the region's top height (first the median around the peak, then the
       median of the grown region, grown once more). The tolerance is relative to the top, not
       between neighbours, so the growth stops at the top edge even where a tilted camera sees
       the side wall as a gentle height ramp down to the table or to a lower, touching object.
       Holes (dropouts, noise) are filled, and so are notches in the rim (a rim pixel whose
       noisy, filtered height falls outside the tolerance): a closing by a 3 x 3 square adds
       them where no picked object explains them. The top height is the median of the
       region's unfiltered heights, as the filter mixes the rim with the table.
    3. Trace the region's outer boundary along the pixel edges (crack following; a point is the
       middle of an edge between an inside and an outside pixel, so the outline is not biased
       half a pixel inwards) and back-project each point's pixel ray onto the plane
       ``z = table + top height``, not onto the table: a tilted camera sees a prism's top edge
       at the top height, and its footprint equals its top outline. Where the inside pixel is
       clearly below the flat top (the region reaches a little down a visible side wall), the
       plane of that pixel's own height is used, which puts the point on the wall, i.e. on
       the footprint's edge. The pixels that step 2 filled in, not grown, are back-projected at
       the top height: their filtered heights are noise, or a side wall's next to the top.
    4. Mark the region as used, and every other pixel whose 3-D point lies in the picked prism
       (its side walls) as explained: never a peak, and joining a later region only along its
       flat top (the strip beside a shared edge). Go back to 1 until no region is left or
       ``max_objects`` objects are picked.

    With ``subpixel=True``, step 3 moves each crack's point along the line of pixel centres
    through its inside pixel and its outside neighbour to where the height crosses half the top
    height (linear interpolation between pixel centres; unfiltered heights, filtered ones where
    a reading is missing):
    in an anti-aliased depth image (``cage_env``'s ``depth_supersample > 1``) a pixel on the
    outline mixes the top and the table in proportion to its coverage, so that crossing is the
    outline to a fraction of a pixel. The point is back-projected onto the top plane or onto
    the plane of half the top height, whichever lies further inside the object: a hidden side
    wall leaves a top-to-table step at the top edge, a visible one a ramp whose midpoint is at
    half height on the wall, i.e. over the footprint's edge. A crack keeps its crack point
    where its line (as long as a side wall's image plus a margin) finds no crossing before
    it leaves the image or meets an object picked earlier, where it does not go on down to
    the table (beside a lower object the half height is not the edge), or where the
    crossing would move the point more than two pixels.

    Where a higher object hides part of a lower one, the lower boundary follows the visible
    part. An object cut by the image border gets the border as part of its outline. The tops
    are assumed flat (prisms); a strongly curved top is cut at ``continuity_m`` below its peak.

    Parameters
    ----------
    depth : (H, W) array
        Camera z-depth in metres; NaN, inf, 0 and negative values are missing pixels.
    camera : Camera
        Intrinsics and pose; ``(H, W) == (camera.height, camera.width)``.
    min_height_m : float
        Pixels at most this high above the table (metres) are table. Raised to
        ``_TABLE_SIGMAS`` (4) robust standard deviations of the filtered table heights when
        the depth map is noisier than that (Kinect noise grows with depth).
    continuity_m : float
        Region growing tolerance (metres) around the region's top height. Touching objects
        whose heights differ by less than this merge.
    min_pixels : int or None
        Regions with fewer pixels are noise. None: ``_MIN_PIXELS`` (16) or as many pixels as
        cover ``_MIN_AREA_M2`` (1 cm^2) of table at the image centre, whichever is more (16 at
        64 x 64, about 140 at 480 x 480 from 0.5 m with a 45 degree field of view).
    max_objects : int or None
        Stop after this many objects (None: all).
    smooth : int
        Odd side of the median filter window in pixels; 1 turns the filter off.
    subpixel : bool
        Refine the outline to the half-height crossing (see step 3). Default False.

    Returns
    -------
    list of Segment
        In pick order (highest first). Empty when nothing stands above the table, including an
        all-missing depth map.

    Examples
    --------
    >>> import numpy as np
    >>> from analytic.camera import Camera
    >>> cam = Camera.look_down(width=64, height=64, height_m=0.5)
    >>> u, v = cam.pixel_centres()
    >>> xy = cam.backproject_to_table(u, v)
    >>> depth = cam.depth_of_table(u, v)
    >>> depth[np.hypot(*np.moveaxis(xy - [0.03, 0.0], -1, 0)) < 0.04] = 0.48  # 2 cm disc
    >>> depth[np.all(np.abs(xy - [-0.04, 0.0]) < 0.03, axis=-1)] = 0.46  # 4 cm box, touching
    >>> [round(s.height_m, 3) for s in segment_objects(depth, cam)]
    [0.04, 0.02]
    >>> segment_objects(np.full((64, 64), np.nan), cam)
    []
    """
    d = _check_depth(depth, camera)
    min_height_m = check_metres("min_height_m", min_height_m, positive=True)
    continuity_m = check_metres("continuity_m", continuity_m, positive=True)
    if min_pixels is None:
        min_pixels = _default_min_pixels(camera)
    min_pixels = check_count("min_pixels", min_pixels, 1)
    if max_objects is not None:
        max_objects = check_count("max_objects", max_objects, 0)
    smooth = check_count("smooth", smooth, 1)
    widest = 2 * max(camera.height, camera.width) + 1  # covers the image from any pixel
    if smooth % 2 == 0 or smooth > widest:  # 1001 asked numpy for 30 GiB at 64 px
        raise ValueError(
            f"smooth must be an odd window size in pixels, at most {widest} (twice the "
            f"image's larger side, plus one), got {smooth}"
        )
    subpixel = check_flag("subpixel", subpixel)

    ray = camera.pixel_rays_world()  # (H, W, 3)
    d_f = _nan_median(d, smooth)
    h = camera.position[2] + d_f * ray[..., 2] - camera.table_height_m  # (H, W) metres
    h_raw = camera.position[2] + d * ray[..., 2] - camera.table_height_m  # unfiltered, NaN missing
    with np.errstate(invalid="ignore"):
        table = h[::2, ::2][h[::2, ::2] < min_height_m]  # a quarter of the pixels is plenty
        if table.size:  # noisier than min_height_m allows: raise it to _TABLE_SIGMAS sigmas
            sigma = 1.4826 * float(np.median(np.abs(table - np.median(table))))
            min_height_m = max(min_height_m, _TABLE_SIGMAS * sigma)
        above = h > min_height_m
    taken = np.zeros_like(above)  # pixels of picked objects' regions
    explained = np.zeros_like(above)  # pixels seeing a picked object (never a peak)
    segments: list[Segment] = []
    while max_objects is None or len(segments) < max_objects:
        free = above & ~taken
        cand = free & ~explained
        lab, n = ndimage.label(cand, structure=_EIGHT)
        if n == 0:
            break
        big = np.bincount(lab.ravel(), minlength=n + 1) >= min_pixels
        big[0] = False
        ok = big[lab]
        if not ok.any():
            break
        peak = np.unravel_index(int(np.argmax(np.where(ok, h, -np.inf))), h.shape)
        region, top, spread = _grow(h, lab, peak, free, explained, continuity_m, h_raw)
        if region.sum() < min_pixels:
            taken |= region  # noise: never a peak again
            continue
        box = _bbox(region, 1 + _NOTCH_PX)
        mask = np.zeros_like(region)
        mask[box] = ndimage.binary_fill_holes(region[box])
        if _NOTCH_PX:  # notches at the rim, as holes, with pixels no picked object explains
            eligible = ~taken[box] & ~explained[box]
            closed = ndimage.binary_closing(mask[box], _EIGHT, iterations=_NOTCH_PX)
            mask[box] = ndimage.binary_fill_holes(mask[box] | (closed & eligible))
        rows, cols, u, v = _trace(mask)
        h_edge = np.where(region, h, top)  # filled in, not grown: at the top height
        z = camera.table_height_m + _edge_heights(h_edge, rows, cols, top, spread)
        dirs = camera.rays_world(u, v)  # (n, 3) world
        xy = camera.position[:2] + dirs[:, :2] * ((z - camera.position[2]) / dirs[:, 2])[:, None]
        if subpixel:
            h_sub = np.where(np.isfinite(h_raw), h_raw, h)  # missing: the filtered height
            xy = _subpixel_outline(
                camera, h_sub, (taken | explained) & ~mask, rows, cols, u, v, xy, top
            )
        if signed_area(xy) < 0:
            xy, rows, cols = xy[::-1], rows[::-1], cols[::-1]
        taken |= mask
        if max_objects is None or len(segments) + 1 < max_objects:  # a later pick reads it
            explained |= _sees_prism(camera, d_f, ray, h, free & ~mask, mask, xy, top, continuity_m)
        pixels = np.stack([rows, cols], axis=1).astype(int)
        for a in (xy, pixels, mask):
            a.setflags(write=False)
        segments.append(Segment(xy, pixels, mask, float(top), (int(peak[0]), int(peak[1]))))
    return segments


def extract_boundary(depth: np.ndarray, camera: Camera, **kwargs) -> np.ndarray:
    """Boundary ``(n, 2)`` (world metres, CCW, not closed) of the first object picked.

    Takes the keyword arguments of :func:`segment_objects`. Raises ``ValueError`` when no object
    stands above the table.

    Examples
    --------
    >>> import numpy as np
    >>> from analytic.camera import Camera
    >>> cam = Camera.look_down(width=32, height=32, height_m=0.5)
    >>> u, v = cam.pixel_centres()
    >>> depth = cam.depth_of_table(u, v)
    >>> depth[8:24, 8:24] = 0.45
    >>> extract_boundary(depth, cam).shape
    (64, 2)
    >>> extract_boundary(depth * 0 + np.nan, cam)
    Traceback (most recent call last):
    ...
    ValueError: no object in the depth image: nothing stands above the table (min_height_m=0.004)
    """
    kwargs["max_objects"] = 1
    segs = segment_objects(depth, camera, **kwargs)
    if not segs:
        raise ValueError(
            "no object in the depth image: nothing stands above the table "
            f"(min_height_m={kwargs.get('min_height_m', _MIN_HEIGHT_M)})"
        )
    return segs[0].boundary


# --------------------------------------------------------------------------- helpers
def _default_min_pixels(camera: Camera) -> int:
    """``_MIN_PIXELS`` or the pixels covering ``_MIN_AREA_M2`` of table at the image centre."""
    z = float(camera.depth_of_table(np.array(camera.cx), np.array(camera.cy)))
    if not np.isfinite(z):  # the optical axis misses the table: fall back to the fixed count
        return _MIN_PIXELS
    return max(_MIN_PIXELS, int(np.ceil(_MIN_AREA_M2 * camera.fx * camera.fy / z**2)))


def _nan_median(d: np.ndarray, size: int) -> np.ndarray:
    """Median over ``size x size`` windows ignoring NaN (NaN where a window has no value)."""
    if size == 1:
        return d.copy()
    r = size // 2
    H, W = d.shape
    p = np.pad(d, r, constant_values=np.nan)
    st = np.stack([p[i : i + H, j : j + W] for i in range(size) for j in range(size)])
    valid = np.isfinite(st)
    count = valid.sum(axis=0)
    st = np.sort(np.where(valid, st, np.inf), axis=0)  # missing sort last
    lo = np.take_along_axis(st, np.maximum((count - 1) // 2, 0)[None], axis=0)[0]
    hi = np.take_along_axis(st, np.minimum(count // 2, size * size - 1)[None], axis=0)[0]
    with np.errstate(invalid="ignore"):
        out = 0.5 * (lo + hi)
    out[count == 0] = np.nan
    return out


def _grow(h, lab, peak, free, explained, tol_m, h_raw=None):
    """Region grown from ``peak``, its top height, and the robust spread of its heights (metres).

    The region is the 8-connected set of unexplained pixels around ``peak`` within ``tol_m`` of
    the top height (first the median of the 5 x 5 window at the peak, then the region's median,
    grown once more), together with the explained pixels at most ``_SUPPRESS_PX + 1`` pixels from
    it whose height matches the flat top (within ``_RESTORE_SIGMAS`` robust sigmas or
    ``_RESTORE_M``): the strip along an edge shared with an object picked before, which that
    object's wall test claims too, but not the walls of that object above or below the top.

    The top height returned is the median of the region's unfiltered heights ``h_raw`` (NaN
    where missing), where at least ``_MIN_PIXELS`` are present: a rim pixel's filtered height
    mixes the top with the table, and at 64 px, where a third of the region is rim, the median
    of the filtered heights read the top 0.3 mm low on average.
    """
    box = ndimage.find_objects((lab == lab[peak]).astype(np.int8))[0]
    m = _SUPPRESS_PX + 1
    box = tuple(slice(max(b.start - m, 0), b.stop + m) for b in box)
    sub_h, sub_free, sub_exp = h[box], free[box] & ~explained[box], free[box] & explained[box]
    pr, pc = peak[0] - box[0].start, peak[1] - box[1].start
    win = (slice(max(pr - 2, 0), pr + 3), slice(max(pc - 2, 0), pc + 3))
    top = float(np.median(sub_h[win][sub_free[win]]))
    region = np.zeros_like(sub_free)
    for _ in range(2):
        with np.errstate(invalid="ignore"):
            near = np.abs(sub_h - top) <= tol_m
        ok = sub_free & near
        ok[pr, pc] = True
        rl, _ = ndimage.label(ok, structure=_EIGHT)
        region = rl == rl[pr, pc]
        top = float(np.median(sub_h[region]))
    if h_raw is not None:
        # The median filter mixes the rim pixels with the table: the top from the region's own
        # readings, where enough are present.
        raw = h_raw[box][region]
        raw = raw[np.isfinite(raw)]
        if raw.size >= _MIN_PIXELS:
            top = float(np.median(raw))
    spread = 1.4826 * float(np.median(np.abs(sub_h[region] - top)))  # robust sigma (metres)
    if sub_exp.any():
        with np.errstate(invalid="ignore"):
            flat = np.abs(sub_h - top) <= min(tol_m, max(_RESTORE_SIGMAS * spread, _RESTORE_M))
        region |= sub_exp & flat & ndimage.binary_dilation(region, _EIGHT, iterations=m)
        rl, _ = ndimage.label(region, structure=_EIGHT)
        region = rl == rl[pr, pc]
    full = np.zeros_like(free)
    full[box] = region
    return full, top, spread


# Crack following. Directions (drow, dcol): 0 east, 1 south, 2 west, 3 north. Walking with the
# region on the right-hand side of the screen (row axis down).
_STEP = ((0, 1), (1, 0), (0, -1), (-1, 0))
# At the vertex reached, offsets (from the vertex, in padded-pixel indices) of the pixel ahead on
# the right and ahead on the left.
_AHEAD_RIGHT = ((0, 0), (0, -1), (-1, -1), (-1, 0))
_AHEAD_LEFT = ((-1, 0), (0, 0), (0, -1), (-1, -1))
# Inside pixel of the crack walked from vertex (r, c) in each direction.
_INSIDE = ((0, 0), (0, -1), (-1, -1), (-1, 0))


def _trace(mask: np.ndarray):
    """Outer boundary of the 8-connected region in ``mask`` by crack following.

    Returns ``rows, cols`` (inside pixel of each crack) and ``u, v`` (continuous pixel
    coordinates of each crack's midpoint), in order, clockwise on the screen.
    """
    r_idx, c_idx = np.nonzero(mask)
    r0, c0 = int(r_idx[0]), int(c_idx[0])  # first in raster order: its top edge is exposed
    r_lo, c_lo = r0, int(c_idx.min())
    sub = mask[r_lo : int(r_idx.max()) + 1, c_lo : int(c_idx.max()) + 1]
    P = np.pad(sub, 1).tolist()  # padded, so vertex (r, c) touches pixels P[r-1|r][c-1|c]
    start = (1, c0 - c_lo + 1)
    r, c, dirn = start[0], start[1], 0
    rows, cols, um, vm = [], [], [], []
    while True:
        dr, dc = _STEP[dirn]
        ir, ic = _INSIDE[dirn]
        rows.append(r + ir)
        cols.append(c + ic)
        vm.append(r + 0.5 * dr)
        um.append(c + 0.5 * dc)
        r, c = r + dr, c + dc
        ar, ac = _AHEAD_LEFT[dirn]
        br, bc = _AHEAD_RIGHT[dirn]
        if P[r + ar][c + ac]:
            dirn = (dirn - 1) % 4  # turn left (a diagonal touch counts as connected)
        elif not P[r + br][c + bc]:
            dirn = (dirn + 1) % 4  # turn right
        if (r, c) == start and dirn == 0:
            break
    off_r, off_c = r_lo - 1, c_lo - 1  # padded sub-image indices back to image indices
    # A vertex index of the padded sub-image is also the continuous coordinate minus the offset.
    return (
        np.asarray(rows) + off_r,
        np.asarray(cols) + off_c,
        np.asarray(um) + off_c,
        np.asarray(vm) + off_r,
    )


def _edge_heights(h, rows, cols, top, spread) -> np.ndarray:
    """Height above the table (metres) at which each boundary crack meets the object's outline.

    The top edge of a flat-topped prism is at the top height ``top``. Where the inside pixel is
    clearly off the flat top (more than ``_RESTORE_SIGMAS`` robust sigmas ``spread`` or
    ``_RESTORE_M`` away), it sees a side wall, and its own height puts the point on the wall,
    i.e. on the footprint's edge. Where a higher object hides part of the edge, the boundary
    follows what is visible (it lies inside the true footprint there).
    """
    h_in = h[rows, cols]
    flat = max(_RESTORE_SIGMAS * spread, _RESTORE_M)
    with np.errstate(invalid="ignore"):
        return np.where(np.abs(h_in - top) > flat, h_in, top)


def _subpixel_outline(camera, h, blocked_px, rows, cols, u, v, xy, top) -> np.ndarray:
    """The outline points of :func:`segment_objects` step 3 with ``subpixel=True``.

    ``h``: (H, W) heights (metres; NaN only where the filtered image is missing too);
    ``blocked_px``: (H, W) bool, pixels of objects picked before and of their walls;
    ``rows, cols, u, v``: the traced cracks (inside pixel, midpoint); ``xy``: their outline
    points (world metres), kept where no crossing is found; ``top``: top height (metres).

    A crossing counts only where the line goes on down to the table (below
    ``_SUBPIXEL_TABLE`` of the top height) before it ends: beside a lower object the half
    height says nothing about where the edge is.
    """
    H, W = h.shape
    half = 0.5 * top
    t0 = camera.table_height_m
    n = len(rows)
    # Outward pixel step of each crack: its midpoint is half a pixel from the inside centre.
    dc = np.rint(2.0 * (u - (cols + 0.5))).astype(int)
    dr = np.rint(2.0 * (v - (rows + 0.5))).astype(int)
    # How far (pixels) a side wall of this height reaches in the image, with a margin.
    up = camera.project(np.column_stack([xy, np.full(n, t0 + top)]))
    down = camera.project(np.column_stack([xy, np.full(n, t0)]))
    with np.errstate(invalid="ignore"):
        wall = np.nanmax(np.hypot(up[0] - down[0], up[1] - down[1]))
    reach = 2 + (int(np.ceil(1.5 * wall)) if np.isfinite(wall) else 0)
    j = np.arange(-reach, reach + 1)  # samples along the line, 0 = the inside pixel
    i0 = reach  # column of the inside pixel
    m = len(j)
    rr = rows[:, None] + j[None] * dr[:, None]
    cc = cols[:, None] + j[None] * dc[:, None]
    inside_img = (rr >= 0) & (rr < H) & (cc >= 0) & (cc < W)
    rr_c, cc_c = np.clip(rr, 0, H - 1), np.clip(cc, 0, W - 1)
    g = h[rr_c, cc_c]
    # The line ends at the image border and at an object picked before, on either side.
    stop = ~inside_img | (blocked_px[rr_c, cc_c] & (j[None] != 0))
    beyond = np.zeros_like(stop)
    beyond[:, i0 + 1 :] = np.cumsum(stop[:, i0 + 1 :], axis=1) > 0
    beyond[:, :i0] = np.cumsum(stop[:, :i0][:, ::-1], axis=1)[:, ::-1] > 0
    valid = np.isfinite(g) & ~beyond
    above = valid & (g >= half)
    below = valid & (g < half)
    table = valid & (g < _SUBPIXEL_TABLE * top)
    # Does the line reach the table at or after each sample?
    table_after = np.cumsum(table[:, ::-1], axis=1)[:, ::-1] > 0
    # Previous valid sample of every sample.
    cols_j = np.broadcast_to(np.arange(m), (n, m))
    last = np.maximum.accumulate(np.where(valid, cols_j, -1), axis=1)
    prev = np.full((n, m), -1)
    prev[:, 1:] = last[:, :-1]
    p_safe = np.maximum(prev, 0)
    rows_i = np.arange(n)[:, None]
    cand = below & table_after & (prev >= 0) & above[rows_i, p_safe]  # above -> below, outward
    g_p = g[rows_i, p_safe]
    with np.errstate(divide="ignore", invalid="ignore"):
        t_all = p_safe + (g_p - half) / (g_p - g) * (cols_j - p_safe) - i0
    # The crossing nearest the crack (half a pixel out), in pixels from the inside pixel.
    dist = np.where(cand & np.isfinite(t_all), np.abs(t_all - 0.5), np.inf)
    best = np.argmin(dist, axis=1)
    idx = np.arange(n)
    ok = np.isfinite(dist[idx, best])
    t = np.where(ok, t_all[idx, best], 0.5)
    dirs = camera.rays_world(cols + 0.5 + t * dc, rows + 0.5 + t * dr)
    o = camera.position

    def on_plane(z):
        return o[:2] + dirs[:, :2] * ((z - o[2]) / dirs[:, 2])[:, None]

    p_top, p_half = on_plane(t0 + top), on_plane(t0 + half)
    # Of the two, the one further inside is on the footprint's edge: where the side wall is
    # hidden, the top-to-table step is at the top edge and the half-height point lies beyond
    # it; where the wall is seen, the half-height point is on the wall and the top point
    # beyond. Inside is judged along the outline's normal: the chord over _NORMAL_SPAN cracks
    # either side (not the crack's axis, which on a slanted edge may point to the other side
    # of the ray).
    span = min(_NORMAL_SPAN, max(1, (n - 1) // 2))
    chord = np.roll(xy, -span, axis=0) - np.roll(xy, span, axis=0)
    outward = np.stack([chord[:, 1], -chord[:, 0]], axis=1)  # right of the chord: CCW outward
    if signed_area(xy) < 0:
        outward = -outward
    use_half = np.sum((p_half - p_top) * outward, axis=1) < 0
    refined = np.where(use_half[:, None], p_half, p_top)
    # A crossing that moves the point more than _SUBPIXEL_MAX_PX pixels (the world distance
    # between the crack's two pixel centres on the top plane) from its crack point is not the
    # outline (e.g. the silhouette of a corner's vertical edge, seen from a wall pixel).
    ends = camera.rays_world(
        np.stack([cols + 0.5, cols + 0.5 + dc]), np.stack([rows + 0.5, rows + 0.5 + dr])
    )
    ends = o[:2] + ends[..., :2] * ((t0 + top - o[2]) / ends[..., 2])[..., None]
    pixel_m = np.linalg.norm(ends[1] - ends[0], axis=1)
    keep = ~ok | (np.linalg.norm(refined - xy, axis=1) > _SUBPIXEL_MAX_PX * pixel_m)
    return np.where(keep[:, None], xy, refined)


def _sees_prism(camera, d_f, ray, h, cand, mask, xy, top, tol_m) -> np.ndarray:
    """Pixels of ``cand`` whose 3-D point lies in the prism under the top outline ``mask``.

    A pixel's point lies in the prism when it is at most the top height (plus ``tol_m``) and,
    lifted vertically to the top plane and projected back into the image, lands in ``mask``
    dilated by ``_SUPPRESS_PX`` pixels. These are the picked object's side walls. Only pixels
    in the image's bounding box of the prism (outline ``xy`` between the table and the top) are
    looked at.
    """
    out = np.zeros_like(cand)
    z = np.repeat([camera.table_height_m, camera.table_height_m + top], len(xy))
    u, v, _ = camera.project(np.column_stack([np.tile(xy, (2, 1)), z]))  # prism's outlines
    pad = _SUPPRESS_PX + 2
    H, W = cand.shape
    r0, r1 = max(int(np.floor(np.nanmin(v))) - pad, 0), min(int(np.ceil(np.nanmax(v))) + pad, H)
    c0, c1 = max(int(np.floor(np.nanmin(u))) - pad, 0), min(int(np.ceil(np.nanmax(u))) + pad, W)
    if r0 >= r1 or c0 >= c1:
        return out
    sub = cand[r0:r1, c0:c1] & (h[r0:r1, c0:c1] <= top + tol_m)
    rr, cc = np.nonzero(sub)
    if rr.size == 0:
        return out
    rr, cc = rr + r0, cc + c0
    pts = camera.position + ray[rr, cc] * d_f[rr, cc, None]
    pts[:, 2] = camera.table_height_m + top
    u, v, z = camera.project(pts)
    grown = ndimage.binary_dilation(mask[r0:r1, c0:c1], structure=_EIGHT, iterations=_SUPPRESS_PX)
    with np.errstate(invalid="ignore"):
        inside = (z > 0) & (u >= c0) & (v >= r0) & (u < c1) & (v < r1)
    hit = np.zeros(rr.shape, dtype=bool)
    hit[inside] = grown[np.floor(v[inside]).astype(int) - r0, np.floor(u[inside]).astype(int) - c0]
    out[rr[hit], cc[hit]] = True
    return out


def _bbox(mask: np.ndarray, pad: int) -> tuple[slice, slice]:
    """Bounding box of ``mask``'s True pixels, padded by ``pad`` and clipped to the image."""
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    return (
        slice(max(rows[0] - pad, 0), min(rows[-1] + 1 + pad, mask.shape[0])),
        slice(max(cols[0] - pad, 0), min(cols[-1] + 1 + pad, mask.shape[1])),
    )
