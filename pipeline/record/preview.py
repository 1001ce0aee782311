"""Contact sheet of pre-action frames, so a person can see the randomised world."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from infra.atomic import atomic_open
from pipeline.record.mcap_io import read_episode

SCALE = 2
LABEL_H = 30


def contact_sheet(episode_paths: list[Path], columns: int = 4) -> np.ndarray:
    """Grid of frame 0 of each episode with its rack (tubes x spacing), target, arm, mode and outcome: (H, W, 3) uint8 RGB."""
    if not episode_paths:
        raise ValueError("contact sheet needs at least one episode")
    tiles = []
    for path in episode_paths:
        record = read_episode(path)
        frame = record.frame(0)
        frame = cv2.resize(frame, (frame.shape[1] * SCALE, frame.shape[0] * SCALE), interpolation=cv2.INTER_NEAREST)
        meta, outcome = record.meta, record.outcome
        label = np.full((LABEL_H, frame.shape[1], 3), 255, np.uint8)
        occ = ",".join(meta["notes"][i] for i in meta["scene"]["occluded"]) or "-"
        vib = ",".join(meta["notes"][v["tube"]] for v in meta["scene"]["vibrating"]) or "-"
        text1 = (
            f"#{meta['episode_index']} {len(meta['notes'])}x{100 * record.rack_spacing_m:.1f}cm {meta['target_note']} "
            f"{meta['strike']['arm'][0].upper()} {meta['strike']['mode']}"
        )
        text2 = f"occ {occ} vib {vib} {'ok' if outcome['success'] else outcome['reason']}"
        colour = (0, 110, 0) if outcome["success"] else (200, 0, 0)
        cv2.putText(label, text1, (3, 12), cv2.FONT_HERSHEY_SIMPLEX, 0.36, (0, 0, 0), 1, cv2.LINE_AA)
        cv2.putText(label, text2, (3, 26), cv2.FONT_HERSHEY_SIMPLEX, 0.34, colour, 1, cv2.LINE_AA)
        tiles.append(np.vstack([frame, label]))
    blank = np.full_like(tiles[0], 255)
    while len(tiles) % columns:
        tiles.append(blank)
    rows = [np.hstack(tiles[r : r + columns]) for r in range(0, len(tiles), columns)]
    return np.vstack(rows)


def write_contact_sheet(episode_paths: list[Path], png_path: Path | str, columns: int = 4) -> None:
    """Write the first frames of `episode_paths` as one PNG grid of `columns` columns."""
    sheet = contact_sheet(episode_paths, columns)
    ok, buf = cv2.imencode(".png", cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError("PNG encoding failed")
    with atomic_open(png_path, "wb") as handle:
        handle.write(buf.tobytes())
