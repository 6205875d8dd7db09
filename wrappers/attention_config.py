"""Section III-B: the parameters of the visual cues, ``AttentionConfig``.

One frozen dataclass, ``AttentionConfig``, read by ``segmentation.py`` (segments, saliency, masks,
the frame-difference motion), ``working_memory.py`` (slots, association, inhibition of return,
re-identification, O_M) and ``attention.py`` (the two together, and V_M). The reasons for each value
are in docs/METHOD.md "Visual cues".
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["AttentionConfig"]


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
    min_area_frac: float = 0.0008  # smallest segment, fraction of image area; chosen, idem
    max_area_frac: float = 0.3  # largest segment (bigger is background); chosen, idem
    max_borders: int = 3  # a segment touching more image borders is background (table); chosen
    background_static_frames: int = 60  # frames (2 s) without change that make a pixel background; chosen
    background_min_frac: float = 0.05  # a dropped segment this large gives a background colour; chosen
    background_colour_dist: float = 6.0  # Lab distance to a background colour that is background; chosen
    background_memory: int = 300  # frames a background colour is remembered; chosen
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
    background_bin: bool = True  # pixels within mask_background_dist of a background colour: own class; chosen
    min_thickness: int = 2  # narrower segments (working pixels) are colour fringes along edges; chosen
    recall_frames: int = (
        150  # frames a forgotten protoobject is remembered to re-identify it (0: off); chosen, docs/RESULTS.md
    )
    recall_beliefs: bool = False  # a re-identified protoobject also takes back P(self), P(usable); chosen, idem
    recall_dist: float = 0.1  # centroid distance (fraction of diagonal) to re-identify it; chosen
    recall_over_ior: bool = True  # a re-identified protoobject is exempt from inhibition of return; chosen

    def __post_init__(self) -> None:
        if self.n_slots < 1:
            raise ValueError(f"AttentionConfig.n_slots must be >= 1, got {self.n_slots}")
        if not 0 < self.min_area_frac < self.max_area_frac <= 1:
            raise ValueError("AttentionConfig: 0 < min_area_frac < max_area_frac <= 1 is required")
        if self.motion_high <= self.motion_low or self.move_high <= self.move_low:
            raise ValueError("AttentionConfig: each *_high must exceed its *_low")
        if self.history < 1 or self.work_width < 8:
            raise ValueError("AttentionConfig: history >= 1 and work_width >= 8 are required")
        if self.recall_frames < 0 or self.recall_dist < 0:
            raise ValueError(
                f"AttentionConfig: recall_frames and recall_dist must be >= 0, got "
                f"{self.recall_frames}, {self.recall_dist}"
            )
