"""Section III-B: the parameters of the visual cues, ``AttentionConfig``.

One frozen dataclass, ``AttentionConfig``, read by ``segmentation.py`` (segments, saliency, masks,
the frame-difference motion), ``working_memory.py`` (slots, association, inhibition of return,
re-identification, O_M) and ``attention.py`` (the two together, and V_M). The reasons for each value
are in docs/METHOD.md "Visual cues".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from .validation import (
    FLAG,
    FRAMES,
    NON_NEGATIVE,
    POSITIVE,
    PROBABILITY,
    Custom,
    Int,
    Real,
    Rule,
    is_int,
    validate,
)

__all__ = ["AttentionConfig"]


def _rgb_colours(value: object) -> bool:
    return isinstance(value, (tuple, list)) and all(
        isinstance(c, (tuple, list)) and len(c) == 3 and all(is_int(x) and 0 <= int(x) <= 255 for x in c) for c in value
    )


@dataclass(frozen=True)
class AttentionConfig:
    """Parameters of saliency, segmentation and working memory (docs/METHOD.md "Visual cues")."""

    n_slots: int = 6  # working-memory capacity K; paper Figs. 4 and 6 (six tracked protoobjects)
    work_width: int = 80  # width of the working resolution (pixels); chosen (speed), see docs/METHOD.md "Left open"
    blur: int = 3  # box blur (pixels) before labelling; chosen, see docs/METHOD.md "Left open"
    hue_bins: int = 12  # hue bins of chromatic pixels; chosen, idem
    min_saturation: int = 70  # HSV saturation (0-255) above which a pixel is chromatic; chosen, idem
    min_value: int = 40  # HSV value below which a pixel is dark (achromatic); chosen, idem
    value_bins: int = 5  # lightness bins of achromatic pixels; chosen, idem
    saturation_edge: int = 14  # a saturation step (HSV, 0-255) above this between neighbours of one colour bin
    # parts the bin's regions on either side (0: off); two touching objects of one hue bin. Since 0.10, chosen
    # on proc-train (segmentation.py, docs/METHOD.md "Steps inside a colour bin")
    hue_edge: int = 3  # the same for a hue step (HSV hue, 0-179) between chromatic neighbours (0: off); idem
    offset_hue_bins: bool = True  # a region that the hue bins shatter (a hue on a bin edge) and bins offset by half
    # a bin keep whole is one segment of the offset bin (False: 0.12's bins only); segmentation.py, docs/METHOD.md
    min_area_frac: float = 0.0008  # smallest segment, fraction of image area; chosen, idem
    max_area_frac: float = 0.3  # largest segment (bigger is background); chosen, idem
    max_borders: int = 3  # a segment touching more image borders is background (table); chosen
    background_static_frames: int = 60  # frames (2 s) without change that make a pixel background; chosen
    background_min_frac: float = 0.05  # a dropped segment this large gives a background colour; chosen
    background_colour_dist: float = 6.0  # Lab distance to a background colour that is background; chosen
    background_memory: int = 300  # frames a background colour is remembered; chosen
    surround: float = 0.5  # contrast is also taken to each segment's surround, its box grown by this times its
    # size on each side (0: to the image mean only, 0.10); chosen on proc-train (segmentation.py, docs/METHOD.md)
    w_colour: float = 0.3  # weight of colour contrast; chosen (saliency weights), idem
    w_intensity: float = 0.2  # weight of intensity contrast; chosen, idem
    w_bias: float = 0.2  # weight of colour bias; chosen, idem
    w_motion: float = 0.3  # weight of optical flow (frame differencing); chosen, idem
    reference_colours: tuple[tuple[int, int, int], ...] = ()  # RGB colour-bias references; chosen, idem
    motion_low: float = 8.0  # colour-level difference read as no motion; chosen (flow threshold), idem
    motion_high: float = 40.0  # colour-level difference read as full motion; chosen, idem
    match_max_dist: float = 0.06  # centroid distance (fraction of image diagonal) for a match; chosen
    match_max_colour: float = 25.0  # Lab distance for a match; chosen, idem
    max_area_ratio: float = float("inf")  # area change beyond which P(O_M) = 0.5; off (it hid pushes)
    w_match_overlap: float = 1.0  # association weight of box IoU; chosen, idem
    w_match_position: float = 1.0  # association weight of centroid closeness; chosen, idem
    w_match_colour: float = 0.5  # association weight of colour closeness; chosen, idem
    max_missing: int = 8  # frames a slot survives unmatched; chosen, idem
    ior_frames: int = 30  # frames a freed place stays inhibited; chosen, idem
    replace_margin: float = 1.5  # saliency ratio needed to replace a full memory's weakest slot; chosen
    min_age: int = 30  # frames before a slot may be replaced; chosen, idem
    min_saliency: float = 0.15  # segments below this score are not attended; chosen, idem
    min_static_saliency: float = 0.1  # contrast + bias a segment needs to be attended or fill V_M; chosen
    history: int = 5  # frames over which protoobject displacement is measured; chosen, idem
    move_low: float = 0.8  # displacement (pixels at 160 wide) read as still; chosen, idem
    move_high: float = 2.0  # displacement (pixels at 160 wide) read as moving; chosen, idem
    border_one_edge: bool = True  # a box cut by the image border moves with its one free edge; chosen
    segment_move_low: float = 1.0  # two-frame shift of a segment (px at 160 wide) read as still; chosen
    segment_move_high: float = 2.5  # two-frame shift of a segment read as moving (V_M fill); chosen
    refine_masks: bool = True  # full-resolution masks keep only pixels of the segment's colour bin; chosen
    mask_background_dist: float = 12.0  # Lab distance to a background colour that drops a mask pixel; chosen
    refine_min_kept: float = 0.25  # a refined mask keeping less of its upsampled pixels keeps them all; chosen
    refine_own_colour: bool = True  # a mask pixel whose own (unblurred) colour is a background colour is dropped
    # too, not only one whose blurred colour is; chosen on proc-train (segmentation.py, docs/METHOD.md)
    background_bin: bool = True  # pixels within mask_background_dist of a background colour: own class; chosen
    min_thickness: int = 2  # narrower segments (working pixels) are colour fringes along edges; chosen
    fringe_reach: int = 2  # a segment with no inner pixel (none has its 4 neighbours in it) within this many
    # working pixels of a kept segment that has one is taken for that object's fringe of mixed pixels and
    # dropped (0: off); chosen on proc-val (segmentation.py, docs/METHOD.md)
    recall_frames: int = (
        150  # frames a forgotten protoobject is remembered to re-identify it (0: off); chosen, docs/RESULTS.md
    )
    recall_beliefs: bool = False  # a re-identified protoobject also takes back P(self), P(usable); chosen, idem
    recall_known: float = 0.5  # a protoobject whose P(usable) was above this (discovered) is remembered without
    # end and, re-identified, takes back its P(self) and P(usable) (1: off; working_memory.py, docs/METHOD.md)
    recall_dist: float = 0.1  # centroid distance (fraction of diagonal) to re-identify it; chosen
    recall_over_ior: bool = True  # a re-identified protoobject is exempt from inhibition of return; chosen
    recall_max_growth: float = 3.0  # a forgotten protoobject is re-identified only on a segment at most this
    # many times the largest area it has shown, and a known one's slot grown beyond it starts another
    # protoobject: not the arm or the table around its place (inf: off; working_memory.py); chosen on proc-val
    elevation: float = 0.01  # with a depth image: a pixel nearer than the support plane by this share of the
    # plane's depth stands on it (an object, the arm) and is never background; 0: depth unused (segmentation.py)
    w_elevation: float = 0.2  # saliency weight of height contrast (a segment's standing share less its
    # surround's; with elevation > 0); chosen
    elevation_refit: int = 30  # frames between fits of the support plane to the depth image; chosen

    RULES: ClassVar[dict[str, Rule]] = {
        "n_slots": Int(1, 64),
        "work_width": Int(8, 4096),
        "blur": Int(1, 31),
        # colour bins are uint8 labels: hue bins, value bins and the background class share 0-255
        "hue_bins": Int(1, 180),
        "min_saturation": Int(0, 255),
        "min_value": Int(0, 255),
        "value_bins": Int(1, 254),
        "saturation_edge": Int(0, 255),
        "hue_edge": Int(0, 90),
        "offset_hue_bins": FLAG,
        "min_area_frac": Real(0.0, 1.0, lo_open=True),
        "max_area_frac": Real(0.0, 1.0, lo_open=True),
        "max_borders": Int(0, 4),
        "background_static_frames": Int(1, 10**6),
        "background_min_frac": PROBABILITY,
        "background_colour_dist": NON_NEGATIVE,
        "background_memory": FRAMES,
        "surround": Real(0.0, 10.0),
        "w_colour": NON_NEGATIVE,
        "w_intensity": NON_NEGATIVE,
        "w_bias": NON_NEGATIVE,
        "w_motion": NON_NEGATIVE,
        "reference_colours": Custom(_rgb_colours, "a tuple of (r, g, b) integer triples in [0, 255]"),
        "motion_low": Real(0.0, 255.0),
        "motion_high": Real(0.0, 255.0),
        "match_max_dist": POSITIVE,
        "match_max_colour": POSITIVE,
        "max_area_ratio": Real(1.0, math.inf),
        "w_match_overlap": NON_NEGATIVE,
        "w_match_position": NON_NEGATIVE,
        "w_match_colour": NON_NEGATIVE,
        "max_missing": FRAMES,
        "ior_frames": FRAMES,
        "replace_margin": NON_NEGATIVE,
        "min_age": FRAMES,
        "min_saliency": NON_NEGATIVE,
        "min_static_saliency": NON_NEGATIVE,
        "history": Int(1, 1000),
        "move_low": NON_NEGATIVE,
        "move_high": NON_NEGATIVE,
        "border_one_edge": FLAG,
        "segment_move_low": NON_NEGATIVE,
        "segment_move_high": NON_NEGATIVE,
        "refine_masks": FLAG,
        "mask_background_dist": NON_NEGATIVE,
        "refine_min_kept": PROBABILITY,
        "refine_own_colour": FLAG,
        "background_bin": FLAG,
        "min_thickness": Int(0, 4096),
        "fringe_reach": Int(0, 50),
        "recall_frames": FRAMES,
        "recall_beliefs": FLAG,
        "recall_known": PROBABILITY,
        "recall_dist": NON_NEGATIVE,
        "recall_over_ior": FLAG,
        "recall_max_growth": Real(1.0, math.inf),
        "elevation": Real(0.0, 1.0),
        "w_elevation": NON_NEGATIVE,
        "elevation_refit": FRAMES,
    }

    ORDER: ClassVar[tuple[tuple[str, str, bool], ...]] = (
        ("min_area_frac", "max_area_frac", True),
        ("motion_low", "motion_high", True),
        ("move_low", "move_high", True),
        ("segment_move_low", "segment_move_high", True),
    )  # (low, high, strict): low < high when strict, else low <= high

    def __post_init__(self) -> None:
        validate(self, self.RULES, self.ORDER)
        need = 2 * self.hue_bins + self.value_bins + 1 if self.offset_hue_bins else self.hue_bins + self.value_bins
        if need > 255:
            form = "2 * hue_bins + value_bins + 1" if self.offset_hue_bins else "hue_bins + value_bins"
            raise ValueError(
                f"AttentionConfig: {form} <= 255 is required (the colour bins, the background class and, with "
                f"offset_hue_bins, the offset hue bins are uint8 labels), got hue_bins={self.hue_bins}, "
                f"value_bins={self.value_bins}, offset_hue_bins={self.offset_hue_bins}"
            )
