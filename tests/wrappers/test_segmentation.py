"""Segmentation (segmentation.py): the fast forms used per frame give the same numbers as the simple
formulas they replace."""

from __future__ import annotations

import cv2
import numpy as np
from selfdisc_gym.wrappers.attention_config import AttentionConfig
from selfdisc_gym.wrappers.segmentation import Segmentation, norm_rows, rigid_shift, support_plane


def _near_direct(lab: np.ndarray, bg: np.ndarray, lim: float) -> np.ndarray:
    """Per-pixel float32 squared Lab distance below lim^2 to any background colour."""
    px = lab.reshape(-1, 3).astype(np.float32)
    d = px[:, None, :] - bg.astype(np.float32)[None]
    d2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2]
    return np.asarray((d2 < np.float32(lim * lim)).any(axis=1)).reshape(lab.shape[:-1])


def test_near_background_tables_match_direct_formula() -> None:
    rng = np.random.default_rng(1)
    seg = Segmentation((60, 80))
    rgb = rng.integers(0, 256, (60, 80, 3), dtype=np.uint8)
    lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB)
    # background colours on actual pixels' colours (plus a fraction) so that some pixels are near
    seg._bg_lab = lab.reshape(-1, 3)[[5, 900, 3000]].astype(np.float64) + np.array([0.3, -0.7, 0.45])
    lim = seg.config.mask_background_dist
    want = _near_direct(lab, seg._bg_lab, lim)
    assert 0 < want.sum() < want.size
    np.testing.assert_array_equal(seg._near_background(lab), want)


def test_norm_rows_matches_numpy_linalg_norm_bit_for_bit() -> None:
    rng = np.random.default_rng(2)
    x = rng.normal(0, 50, (7, 5, 3))
    np.testing.assert_array_equal(norm_rows(x, 2), np.linalg.norm(x, axis=2))
    np.testing.assert_array_equal(norm_rows(x[:, 0], 1), np.linalg.norm(x[:, 0], axis=1))


def test_rigid_shift_matches_per_axis_formula() -> None:
    """Both axes at once give the docstring's per-axis rule (edges on the border do not count)."""
    rng = np.random.default_rng(3)
    now = rng.integers(0, 20, (200, 4)).astype(float)
    past = now + rng.integers(-3, 4, (200, 4))
    w, h = 18.0, 15.0
    for one_edge in (True, False):
        want = []
        for a, b in zip(now, past, strict=True):
            ok = [
                a[0] > 1 and b[0] > 1,
                a[1] > 1 and b[1] > 1,
                a[2] < w - 1 and b[2] < w - 1,
                a[3] < h - 1 and b[3] < h - 1,
            ]
            d = a - b
            axes = []
            for lo, hi in ((0, 2), (1, 3)):
                if ok[lo] and ok[hi]:
                    same = np.sign(d[lo]) == np.sign(d[hi])
                    axes.append(np.sign(d[lo]) * min(abs(d[lo]), abs(d[hi])) if same else 0.0)
                elif one_edge:
                    axes.append(d[lo] if ok[lo] else (d[hi] if ok[hi] else 0.0))
                else:
                    axes.append(0.0)
            want.append(float(np.hypot(axes[0], axes[1])))
        np.testing.assert_array_equal(rigid_shift(now, past, w, h, one_edge), np.array(want))


def test_motion_table_matches_float32_ramp() -> None:
    rng = np.random.default_rng(4)
    seg = Segmentation((60, 80))
    a, b = (rng.integers(0, 256, (60, 80, 3), dtype=np.uint8) for _ in range(2))
    np.testing.assert_array_equal(seg._motion(a), np.zeros((60, 80), np.float32))
    c = seg.config
    diff = np.abs(b.astype(np.int16) - a.astype(np.int16)).max(axis=2).astype(np.float32)
    want = np.clip((diff - c.motion_low) / (c.motion_high - c.motion_low), 0.0, 1.0)
    got = seg._motion(b)
    assert got.dtype == np.float32 and 0 < (got > 0).mean() < 1
    np.testing.assert_array_equal(got, want)


TABLE, SQUARE, MIX = (150, 120, 90), (0, 200, 0), (75, 160, 45)  # MIX: half the square's, half the table's


def _square_with_strip(square: bool = True, strip_rows: int = 3, strip: tuple[int, int, int] = MIX) -> np.ndarray:
    """A tan table (it touches every border: background), a green square and a strip a few pixels tall
    along its lower edge, drawn at the working size (60x80, no resizing); the three colours fall in
    three colour bins."""
    img = np.full((60, 80, 3), TABLE, np.uint8)
    if square:
        img[20:32, 30:42] = SQUARE
    img[32 : 32 + strip_rows, 30:42] = strip
    return img


def _strip_kept(image: np.ndarray, rows: int = 3, **config: int) -> tuple[bool, bool]:
    seg = Segmentation((60, 80), AttentionConfig(blur=1, **config))
    segs = seg.update(image)
    kept = set(segs.ids.tolist())
    strip, square = int(segs.labels[34, 35]), int(segs.labels[25, 35])
    assert strip > 0 and segs.stats[strip, cv2.CC_STAT_HEIGHT] == rows - 1  # its first row is the colour edge
    return strip in kept, square > 0 and square in kept


def test_a_thin_segment_along_an_objects_edge_is_taken_for_its_fringe_and_dropped() -> None:
    """A strip with no inner pixel beside a kept segment with inner pixels is taken for the object's fringe
    of mixed pixels (proc-val-7: a pushed pink truck's outline read displaced on the table); a strip
    thick enough to have inner pixels is an object beside it, a thin one alone is kept too; with
    fringe_reach 0 nothing is dropped."""
    assert _strip_kept(_square_with_strip()) == (False, True)
    assert _strip_kept(_square_with_strip(), fringe_reach=0) == (True, True)
    assert _strip_kept(_square_with_strip(strip_rows=5), rows=5) == (True, True)
    assert _strip_kept(_square_with_strip(square=False))[0] is True


WOOD = (150, 120, 90)  # a brown table: hue bin 1 of 12, chromatic
ORANGE = (230, 120, 20)  # hue 14 (bin 0), saturation 232
BROWN = (119, 70, 30)  # hue 13 (bin 0), saturation 191: the orange box's hue, less saturated
RED = (214, 39, 33)  # hue 1 (bin 0), saturation 216: the orange box's bin and saturation, another hue
ORANGE_38 = (241, 123, 32)  # proc-train-38's orange box: hue 13, saturation 221


def _kept_areas(
    image: np.ndarray, saturation_edge: int, hue_edge: int = 0, offset_hue_bins: bool = True
) -> list[float]:
    config = AttentionConfig(saturation_edge=saturation_edge, hue_edge=hue_edge, offset_hue_bins=offset_hue_bins)
    return sorted(Segmentation(image.shape[:2], config).update(image).area.tolist())


def test_a_box_against_a_post_of_its_hue_is_cut_along_the_saturation_step() -> None:
    """proc-train-22: an orange box pushed against a brown post of the same hue bin formed one segment,
    which moved, and the post became usable. The two differ in saturation; with ``saturation_edge`` they
    are two segments, without it one."""
    image = np.full((120, 160, 3), WOOD, np.uint8)
    image[40:60, 40:60] = ORANGE
    image[40:60, 60:72] = BROWN
    assert len(_kept_areas(image, 0)) == 1
    box, post = _kept_areas(image, 14)[::-1]
    assert box > 60 and post > 15  # each keeps most of its 100 and 60 working pixels


def test_a_box_against_a_post_of_its_hue_bin_and_saturation_is_cut_along_the_hue_step() -> None:
    """proc-train-38: an orange box pushed against a red post, both in hue bin 0 and equally saturated: one
    segment without ``hue_edge``, two with it (the saturation edge alone does not see them)."""
    image = np.full((120, 160, 3), WOOD, np.uint8)
    image[40:60, 40:60] = ORANGE_38
    image[40:60, 60:72] = RED
    assert len(_kept_areas(image, 14)) == 1
    box, post = _kept_areas(image, 14, hue_edge=3)[::-1]
    assert box > 60 and post > 15


def test_saturation_edges_neither_split_the_faces_of_one_box_nor_shrink_an_object() -> None:
    """The lit and the shaded face of a box differ in brightness, not in saturation: one segment. A blurred
    object rim is a saturation step beside one region only (the table is another colour bin), so an object
    alone keeps every pixel it has without saturation edges."""
    image = np.full((120, 160, 3), WOOD, np.uint8)
    image[40:60, 40:60] = ORANGE
    image[60:70, 40:60] = (np.asarray(ORANGE) * 0.5).astype(np.uint8)  # the shaded face: half the light
    assert _kept_areas(image, 14, hue_edge=3) == _kept_areas(image, 0)
    assert len(_kept_areas(image, 14, hue_edge=3)) == 1


def test_surround_colours_from_the_integral_image_match_the_pixels_around_each_segment() -> None:
    """``_surround_lab``: the mean colour of each segment's grown box without the segment's own pixels,
    from one integral image, equals that mean taken pixel by pixel (then converted to Lab the same way)."""
    rng = np.random.default_rng(3)
    image = np.full((60, 80, 3), WOOD, np.uint8)
    for _ in range(6):  # boxes of random colours and places, some at the image border
        x, y = rng.integers(0, 70), rng.integers(0, 50)
        image[y : y + rng.integers(4, 12), x : x + rng.integers(4, 12)] = rng.integers(0, 256, 3)
    seg = Segmentation((60, 80), AttentionConfig(blur=1, surround=0.5))
    labels, n, stats, _, sm = seg._components(image)
    area = stats[:, cv2.CC_STAT_AREA].astype(np.float64)
    sums = [np.bincount(labels.ravel(), weights=sm[..., c].ravel(), minlength=n) for c in range(3)]
    mean_rgb = np.stack(sums, axis=1) / np.maximum(area, 1.0)[:, None]
    got = seg._surround_lab(sm, stats, mean_rgb, area)
    assert got is not None and n > 6
    want = np.empty((n, 3))
    for i in range(n):
        x0, y0, w, h = stats[i, :4]
        mx, my = max(2, int(np.ceil(0.5 * w))), max(2, int(np.ceil(0.5 * h)))
        box = np.zeros(labels.shape, bool)
        box[max(0, y0 - my) : y0 + h + my, max(0, x0 - mx) : x0 + w + mx] = True
        ring = box & (labels != i)
        want[i] = sm[ring].mean(axis=0) if ring.any() else mean_rgb[i]
    np.testing.assert_allclose(got, seg._to_lab(want), atol=1.0)  # Lab of uint8 colours: one level


def test_a_box_coloured_like_the_image_mean_is_salient_against_its_surround() -> None:
    """proc-train-55: a slate box on the tan table scored under ``min_saliency`` because its contrast was
    taken to the image's mean colour, which the table, the dark floor and the robot set. Here the box is
    the mean of a dark floor and a light table: to the image mean it has almost no contrast, to the table
    around it a large one."""
    floor, table = (40, 40, 45), (200, 185, 160)
    image = np.full((120, 160, 3), table, np.uint8)
    image[:55] = floor
    box = tuple(int(v) for v in image.reshape(-1, 3).mean(axis=0))
    image[80:100, 70:90] = box

    def score(surround: float) -> float:
        segs = Segmentation(image.shape[:2], AttentionConfig(surround=surround)).update(image)
        inside = segs.labels[45, 40]  # the box at the working size (80 wide)
        assert inside > 0 and inside in segs.ids.tolist()
        return float(segs.score[inside])

    min_saliency = AttentionConfig().min_saliency
    assert score(0.0) < min_saliency <= score(0.5)


def _checker(a: tuple[int, int, int], b: tuple[int, int, int], size: int = 24, cell: int = 6) -> np.ndarray:
    rows, cols = np.mgrid[0:size, 0:size]
    out = np.empty((size, size, 3), np.uint8)
    out[...] = a
    out[((rows // cell + cols // cell) % 2) == 1] = b
    return out


TEAL_88, TEAL_92 = (20, 150, 140), (20, 140, 150)  # HSV hue 88 and 92, one saturation: around the bin edge at 90


def test_a_hue_on_a_bin_edge_is_one_segment_of_the_offset_bins() -> None:
    """proc-train-119: a teal cylinder, HSV hue 88-92 around the bin edge at 90, alternated between two
    hue bins and broke into pieces under the smallest segment. In the bins offset by half a bin it lies
    mid-bin: with ``offset_hue_bins`` it is one segment, without it pieces."""
    image = np.full((120, 160, 3), WOOD, np.uint8)
    image[40:64, 40:64] = _checker(TEAL_88, TEAL_92)
    offset = _kept_areas(image, 14, hue_edge=3)
    plain = _kept_areas(image, 14, hue_edge=3, offset_hue_bins=False)
    assert len(offset) == 1 and offset[0] > 80  # one segment, most of the 144 working pixels
    assert max(plain, default=0.0) < 0.3 * offset[0]  # pieces without it


def test_offset_bins_leave_objects_inside_a_bin_as_they_are_and_refine_keeps_both_first_bins() -> None:
    """A region the first bins keep whole is not recoded: the orange box and the red post (one bin, cut on
    the hue step) and a blue box beside a teal checker come out as without ``offset_hue_bins``; the teal
    checker becomes one segment whose full-resolution mask keeps its pixels of both first bins."""
    image = np.full((120, 160, 3), WOOD, np.uint8)
    image[40:60, 40:60] = ORANGE
    image[40:60, 60:72] = RED
    image[70:94, 100:124] = _checker(TEAL_88, TEAL_92)
    image[70:94, 124:136] = (40, 60, 200)  # blue: hue 117, bin 7 (offset bin 8), beside the teal
    points = {"box": (25, 25), "post": (25, 33), "blue": (41, 65), "teal": (41, 56)}  # (row, col) working pixels

    def segments(offset_hue_bins: bool) -> tuple[dict[str, float], dict[str, int]]:
        seg = Segmentation(image.shape[:2], AttentionConfig(offset_hue_bins=offset_hue_bins))
        segs = seg.update(image)
        area = dict(zip(segs.ids.tolist(), segs.area.tolist(), strict=True))
        up = cv2.resize(segs.labels, (160, 120), interpolation=cv2.INTER_NEAREST)
        full = seg.refine(image, up, segs.ids, segs.stats, segs.n)
        at = {k: int(segs.labels[p]) for k, p in points.items()}
        return {k: area.get(v, 0.0) for k, v in at.items()}, {k: int((full == v).sum()) for k, v in at.items()}

    (area_on, full_on), (area_off, _) = segments(True), segments(False)
    for k in ("box", "post", "blue"):
        assert area_on[k] == area_off[k] > 40
    assert area_on["teal"] > 80 and area_off["teal"] < 20
    assert full_on["teal"] >= 0.9 * 4 * area_on["teal"]  # both first bins' full-resolution pixels kept


def _plane_depth(shape: tuple[int, int] = (120, 160)) -> np.ndarray:
    """Depth (m) of a table seen from above and ahead: inverse depth affine in the pixel, 0.5-1.2 m."""
    v, u = np.mgrid[0 : shape[0], 0 : shape[1]].astype(np.float64)
    return (1.0 / (0.83 + 0.0004 * u + 0.008 * v)).astype(np.float32)


def test_support_plane_is_the_largest_plane_of_an_inverse_depth_image() -> None:
    """Affine inverse depth with a block standing on it, an arm-like band across a sixth of the image
    (nearer, at a slant), a farther floor beyond the table's edge and unknown pixels: the fit returns the
    table's own coefficients, from scratch or from a wrong previous plane; with fewer than three known
    pixels, none. (A least-squares start on every pixel was pulled off the table by the arm.)"""
    inv = 1.0 / _plane_depth((60, 80)).astype(np.float64)
    v, u = np.mgrid[0:60, 0:80]
    inv[np.abs(v - 60 + 0.75 * u) < 5] *= 1.3 + 0.004 * u[np.abs(v - 60 + 0.75 * u) < 5]  # the arm
    inv[20:30, 30:42] *= 1.08  # a block, nearer
    inv[:6] *= 0.7  # the floor beyond the table's far edge, farther
    inv[40:44, 5:9] = np.nan
    assert 0.15 < np.mean(np.abs(v - 60 + 0.75 * u) < 5) < 0.2
    for previous in (None, np.array([-0.003, 0.012, 0.99])):
        a, b, c = support_plane(inv, 0.005, previous)
        np.testing.assert_allclose((a, b, c), (0.0004, 0.008, 0.83), rtol=0, atol=1e-7)  # float32 depths
    assert (support_plane(np.full((4, 4), np.nan), 0.005) == 0).all()


def _tan_on_tan(elevation: float, depth: bool = True, frames: int = 0) -> tuple[Segmentation, list[int], int]:
    """A box of the table's own colour (WOOD) standing on it, after ``frames`` frames (default: until the
    table is remembered as background): (segmentation, kept labels at the box's working pixels, refined
    full-resolution pixels of the box)."""
    image = np.full((120, 160, 3), WOOD, np.uint8)
    image[50:74, 70:94] = WOOD
    z = _plane_depth()
    z[50:74, 70:94] /= 1.05  # 5 % nearer than the table behind it (a box ~4 cm tall at 0.8 m)
    seg = Segmentation((120, 160), AttentionConfig(elevation=elevation))
    for _ in range(frames or seg.config.background_static_frames + 2):
        segs = seg.update(image, z if depth else None)
    kept = [int(v) for v in np.unique(segs.labels[26:36, 36:46]) if v in set(segs.ids.tolist())]
    up = cv2.resize(segs.labels, (160, 120), interpolation=cv2.INTER_NEAREST)
    full = seg.refine(image, up, np.array(kept, dtype=np.int64), segs.stats, segs.n)
    return seg, kept, int((full[50:74, 70:94] > 0).sum())


def test_a_box_coloured_like_the_table_is_a_segment_by_its_height() -> None:
    """proc-train-43's tan box on the tan table was the table's own segment. With the depth image and
    ``elevation``, its pixels stand on the support plane: one kept segment covers it and its refined mask
    keeps its pixels; without depth (or with elevation 0) nothing there is kept."""
    seg, kept, full = _tan_on_tan(0.01)
    assert len(kept) == 1 and seg.standing is not None
    assert seg.standing[25:37, 35:47].all() and not seg.standing[:20].any()
    assert full >= 22 * 22  # all but the outline (label boundaries belong to no segment), as for any object
    assert _tan_on_tan(0.01, depth=False)[1] == [] and _tan_on_tan(0.0)[1] == []
    # on the first frame, before any background colour is remembered, its outline parts it from the table
    assert len(_tan_on_tan(0.01, frames=1)[1]) == 1 and _tan_on_tan(0.01, depth=False, frames=1)[1] == []


def test_a_flat_print_is_segmented_as_without_depth() -> None:
    """A sticker lies on the table: nothing of it stands, so its segment's area and score are those of
    the frame without a depth image."""
    image = np.full((120, 160, 3), WOOD, np.uint8)
    image[40:60, 40:60] = ORANGE
    out = []
    for depth in (_plane_depth(), None):
        seg = Segmentation((120, 160), AttentionConfig(elevation=0.01))
        for _ in range(seg.config.background_static_frames + 2):
            segs = seg.update(image, depth)
        out.append((segs.area.tolist(), segs.seg_score.tolist()))
        assert depth is None or not seg.standing.any()
    assert out[0] == out[1] and len(out[0][0]) == 1


def test_height_adds_saliency_by_contrast_to_the_surround_not_by_standing_alone() -> None:
    """A box alone on the table stands in a surround that does not: its score rises by about
    ``w_elevation``. A patch of another colour in the middle of a large block's top stands as much, but so
    does all around it: its score rises by almost nothing (proc-train-33: a sliver of a fixed block's
    face beside a pushed box, made salient by standing alone, was read displaced)."""
    image = np.full((120, 160, 3), WOOD, np.uint8)
    image[30:90, 20:80] = (200, 200, 205)  # a large pale block
    image[54:66, 44:56] = (60, 60, 200)  # a blue patch on its top
    image[40:64, 110:134] = ORANGE  # a box alone
    z = _plane_depth()
    z[30:90, 20:80] /= 1.05
    z[40:64, 110:134] /= 1.05
    scores = []
    for depth in (z, None):
        seg = Segmentation((120, 160), AttentionConfig(elevation=0.01))
        segs = seg.update(image, depth)
        scores.append({k: float(segs.score[segs.labels[p]]) for k, p in {"patch": (30, 25), "box": (26, 61)}.items()})
    gain = {k: scores[0][k] - scores[1][k] for k in scores[0]}
    assert gain["box"] >= 0.8 * AttentionConfig().w_elevation
    assert gain["patch"] <= 0.25 * AttentionConfig().w_elevation
