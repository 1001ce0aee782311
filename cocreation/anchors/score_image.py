"""Render a short phrase as a readable score image with OpenCV: a treble staff with noteheads,
stems, flags, dots and bar lines, and numbered notation (1 = C) beneath it."""

from __future__ import annotations

import cv2
import numpy as np

from pipeline.music.pitch import note_to_midi

WIDTH, HEIGHT = 520, 170
LINE_GAP = 10  # px between staff lines
BOTTOM_LINE_Y = 95  # E4
LEFT = 60
_STEP = {"C": 0, "D": 1, "E": 2, "F": 3, "G": 4, "A": 5, "B": 6}
INK = (20, 20, 20)


def diatonic_step(note: str) -> int:
    """Staff position: C4 = 0, D4 = 1, … (accidentals drawn as a sharp/flat sign)."""
    midi = note_to_midi(note)
    return 7 * (midi // 12 - 5) + _STEP[note[0].upper()]


def _y(step: int) -> int:
    return int(round(BOTTOM_LINE_Y - (step - 2) * LINE_GAP / 2))


def render_score(notes: tuple[str, ...], durations_ql: tuple[float, ...], meter: str, title: str) -> np.ndarray:
    """(HEIGHT, WIDTH, 3) uint8 RGB image of the phrase."""
    img = np.full((HEIGHT, WIDTH, 3), 255, np.uint8)
    cv2.putText(img, title[:70], (8, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.45, INK, 1, cv2.LINE_AA)
    for i in range(5):
        y = BOTTOM_LINE_Y - i * LINE_GAP
        cv2.line(img, (10, y), (WIDTH - 10, y), INK, 1)
    cv2.putText(img, "G", (14, BOTTOM_LINE_Y - 8), cv2.FONT_HERSHEY_TRIPLEX, 1.1, INK, 1, cv2.LINE_AA)  # clef stand-in
    top, bottom = meter.split("/")
    cv2.putText(img, top, (40, BOTTOM_LINE_Y - 22), cv2.FONT_HERSHEY_SIMPLEX, 0.55, INK, 2, cv2.LINE_AA)
    cv2.putText(img, bottom, (40, BOTTOM_LINE_Y - 2), cv2.FONT_HERSHEY_SIMPLEX, 0.55, INK, 2, cv2.LINE_AA)
    bar_ql = float(top) * 4.0 / float(bottom)
    total = sum(durations_ql)
    span = WIDTH - LEFT - 40
    x_of = lambda ql: int(LEFT + 20 + span * ql / max(total, 1e-9))  # noqa: E731
    onset = 0.0
    for note, dur in zip(notes, durations_ql):
        x, step = x_of(onset), diatonic_step(note)
        y = _y(step)
        for ledger in range(0, step - 1, 2) if step <= 0 else range(12, step + 1, 2):  # C4 and above A5
            cv2.line(img, (x - 9, _y(ledger)), (x + 9, _y(ledger)), INK, 1)
        filled = dur < 2.0
        cv2.ellipse(img, (x, y), (6, 4), -20, 0, 360, INK, -1 if filled else 1, cv2.LINE_AA)
        if "#" in note or (len(note) > 2 and note[1] == "b"):
            cv2.putText(img, "#" if "#" in note else "b", (x - 20, y + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, INK, 1, cv2.LINE_AA)
        if dur < 4.0:
            up = step < 6
            sx = x + 6 if up else x - 6
            sy = y - 35 if up else y + 35
            cv2.line(img, (sx, y), (sx, sy), INK, 1)
            base = 1.5 if dur in (0.75, 1.5, 3.0) else 1.0
            flags = {0.5: 1, 0.75: 1, 0.25: 2}.get(dur, 0) if dur / base < 1 else 0
            for f in range(flags):
                fy = sy + (6 * f if up else -6 * f)
                cv2.line(img, (sx, fy), (sx + 8, fy + (10 if up else -10)), INK, 1)
        if dur in (0.75, 1.5, 3.0):
            cv2.circle(img, (x + 10, y), 2, INK, -1)
        degree = "1234567"[_STEP[note[0].upper()]]
        cv2.putText(img, degree, (x - 4, BOTTOM_LINE_Y + 45), cv2.FONT_HERSHEY_SIMPLEX, 0.5, INK, 1, cv2.LINE_AA)
        onset += dur
        if abs(onset / bar_ql - round(onset / bar_ql)) < 1e-6 and onset < total:
            bx = (x_of(onset) + x) // 2 + 6
            cv2.line(img, (bx, BOTTOM_LINE_Y), (bx, BOTTOM_LINE_Y - 4 * LINE_GAP), INK, 1)
    cv2.line(img, (WIDTH - 14, BOTTOM_LINE_Y), (WIDTH - 14, BOTTOM_LINE_Y - 4 * LINE_GAP), INK, 2)
    return img
