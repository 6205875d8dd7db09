"""Contact sheet of the head camera's first frame in the first scenes of a procedural suite.

    python examples/procedural_gallery.py --suite proc-val --count 12 --out docs/figures/procedural_val.png
    python examples/procedural_gallery.py --suite proc-clutter-val --count 8 --out docs/figures/procedural_clutter_val.png

Each tile is the camera image at reset (no image noise, the default light), scaled up, with the
scene's name and its objects' names (the ground-truth segmentation's outline of each object drawn in
white, so a look-alike colour still shows where the object is). The sheet is written atomically.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import cv2
import numpy as np

from selfdisc_gym.env import SelfDiscoverEnv
from selfdisc_gym.scenes import SUITES, scene_specs, suite_names

_SCALE = 3  # image pixels per camera pixel
_COLUMNS = 4
_TEXT = 14  # pixels per text line under a tile


def tile(env: SelfDiscoverEnv, scene: str, lines_below: int = 6) -> np.ndarray:
    """One tile: the scaled camera image, the objects' outlines, the scene's and objects' names
    (``lines_below`` lines of text under the image: the scene's name and at least as many objects)."""
    obs, info = env.reset(seed=0, options={"scene": scene})
    img = cv2.resize(obs["image"], None, fx=_SCALE, fy=_SCALE, interpolation=cv2.INTER_NEAREST)
    seg = cv2.resize(info["seg"].astype(np.uint8), None, fx=_SCALE, fy=_SCALE, interpolation=cv2.INTER_NEAREST)
    for o in info["objects"]:
        mask = (seg == o["label"]).astype(np.uint8)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(img, contours, -1, (255, 255, 255), 1)
    lines = [scene] + [f"{o['label']}: {o['name']}" for o in info["objects"]]
    panel = np.full((_TEXT * max(lines_below, len(lines)) + 4, img.shape[1], 3), 24, np.uint8)
    for k, text in enumerate(lines):
        cv2.putText(panel, text, (4, _TEXT * (k + 1)), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (235, 235, 235), 1, cv2.LINE_AA)
    return np.vstack([img, panel])


def write_png_atomically(path: Path, rgb: np.ndarray) -> None:
    """Encode ``rgb`` as PNG into a temporary file beside ``path``, fsync it, then rename it over ``path``."""
    ok, data = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError(f"could not encode {path.name} as PNG")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.tobytes())
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="proc-val", choices=list(SUITES))
    parser.add_argument("--count", type=int, default=12, help="the first COUNT scenes of the suite")
    parser.add_argument("--out", type=Path, default=Path("docs/figures/procedural_val.png"))
    args = parser.parse_args()
    names = suite_names(args.suite)
    if not 1 <= args.count <= len(names):
        parser.error(f"--count must lie in 1..{len(names)}, got {args.count}")
    env = SelfDiscoverEnv(image_noise=0.0, light_variation=0.0)
    try:
        tiles = []
        shown = names[: args.count]
        lines = 1 + max(len(scene_specs(scene)) for scene in shown)  # one height for every tile
        lines = max(lines, 6)
        for k, scene in enumerate(shown):
            tiles.append(tile(env, scene, lines))
            print(f"[{k + 1}/{args.count}] {scene}", flush=True)
    finally:
        env.close()
    while len(tiles) % _COLUMNS:
        tiles.append(np.zeros_like(tiles[0]))
    gap = np.full((tiles[0].shape[0], 4, 3), 255, np.uint8)
    rows = [
        np.hstack([x for t in tiles[r : r + _COLUMNS] for x in (t, gap)][:-1]) for r in range(0, len(tiles), _COLUMNS)
    ]
    sheet = np.vstack([x for row in rows for x in (row, np.full((4, row.shape[1], 3), 255, np.uint8))][:-1])
    write_png_atomically(args.out, sheet)
    print(f"wrote {args.out} ({sheet.shape[1]}x{sheet.shape[0]})")


if __name__ == "__main__":
    main()
