"""Arrow schemas of the rating study. Rater-facing tables live in `<study>/blind/`; the key that
maps clips to conditions lives in `<study>/key/`, and the raters' secret links in
`<study>/private/`; neither is ever written to a rater-facing file."""

from __future__ import annotations

import pyarrow as pa

AXES = ("intent", "novelty", "coherence", "complementarity")
SCORE_RANGE = (0.0, 100.0)

CLIPS = pa.schema(
    [
        pa.field("clip_id", pa.string(), nullable=False),  # anonymised, random; reveals nothing about the condition
        pa.field("audio_path", pa.string(), nullable=False),  # audio/<clip_id>.wav, relative to the study root: the served copy
        pa.field("duration_s", pa.float64(), nullable=False),  # of the served copy (its group's length), s
        pa.field("brief", pa.string(), nullable=False),  # what raters are told: only what every condition of the clip's session shares
        pa.field("axes", pa.list_(pa.string()), nullable=False),  # the axes this clip is rated on (the study design's, per kind)
        # audio/seed-<token>.<ext>: the human's seed phrase, one file for every clip of its session (null: none)
        pa.field("seed_audio_path", pa.string(), nullable=True),
    ]
)

ASSIGNMENTS = pa.schema(
    [
        pa.field("rater_id", pa.string(), nullable=False),
        pa.field("clip_id", pa.string(), nullable=False),
        pa.field("position", pa.int32(), nullable=False),  # presentation order for this rater, 0-based
    ]
)

RATINGS = pa.schema(
    [
        pa.field("rater_id", pa.string(), nullable=False),
        pa.field("clip_id", pa.string(), nullable=False),
        pa.field("axis", pa.string(), nullable=False),  # one of AXES
        pa.field("score", pa.float64(), nullable=False),  # 0..100
        pa.field("time", pa.timestamp("ms", tz="UTC"), nullable=False),
        pa.field("source", pa.string(), nullable=False),  # "human" or "proxy:<panel>"
    ]
)

KEY = pa.schema(
    [
        pa.field("clip_id", pa.string(), nullable=False),
        pa.field("condition", pa.string(), nullable=False),
        pa.field(
            "listener_brief", pa.string(), nullable=False
        ),  # the full brief computational listeners score against (may differ by condition)
        pa.field(
            "source_sha256", pa.string(), nullable=False
        ),  # the audio's content hash: the same clip keeps its id when a study is rebuilt
        pa.field("analysis_path", pa.string(), nullable=False),  # key/analysis/<token>.<ext>: the unmodified clip the analysis reads
    ]
)
