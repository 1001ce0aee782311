import json

import cv2
import numpy as np
import pytest

from cocreation.anchors.bank import AnchorBank, build_anchors, key_name, parse_meter, parse_tempo
from cocreation.anchors.config import AnchorConfig
from cocreation.anchors.fit import playability, transpose_onto
from cocreation.anchors.styles import STYLES, style_for
from pipeline.music.structured_plan import PlanValidationError, validate_plan
from pipeline.sim.config import DIATONIC7, PENTATONIC5


def test_bank_has_every_style_real_corpus_seeds_images_embeddings_and_valid_plans(small_bank):
    root, stats = small_bank
    bank = AnchorBank.load(root)
    assert len(bank.rows) == 24 and {r["style"] for r in bank.rows} == set(STYLES)
    corpus = [r for r in bank.rows if not r["source"].startswith("handmade/")]
    assert len(corpus) >= 8 and stats["handmade"] == 24 - len(corpus)
    assert {r["source"].split("/")[0] for r in corpus} <= {"ryansMammoth", "essenFolksong"}
    norms = np.linalg.norm(bank.embeddings, axis=1)
    np.testing.assert_allclose(norms, 1.0, atol=1e-4)
    for row in bank.rows:
        assert all(n in DIATONIC7 for n in row["seed_notes"]) and len(row["seed_notes"]) == len(row["seed_durations_ql"])
        image = cv2.imread(str(root / row["score_image"]))
        assert image is not None and image.shape == (170, 520, 3) and (image < 100).mean() > 0.01  # ink on the page
        plan = validate_plan(json.loads(row["expected_plan"]))
        assert plan.style == row["style"] and list(plan.human_seed) == row["seed_notes"] and plan.tempo_bpm == row["tempo_bpm"]
        assert "in_range" in row["playability_tags"] and row["playable"] == ("playable" in row["playability_tags"])


def test_query_returns_matching_styles(small_bank):
    bank = AnchorBank.load(small_bank[0])
    assert bank.query("a sad, slow, mournful lament", k=1)[0][1]["style"] == "sad"
    assert bank.query("dark eerie mysterious music", k=1)[0][1]["style"] == "mysterious"
    top = [r["style"] for _, r in bank.query("happy fast melody", k=3)]
    assert set(top) & {"joyful", "energetic"}
    scores = [s for s, _ in bank.query("happy fast melody", k=5)]
    assert scores == sorted(scores, reverse=True)


def test_explicit_tempo_and_metre_terms_move_the_ranking(small_bank):
    bank = AnchorBank.load(small_bank[0])
    plain = bank.query("music", k=24)
    fast = bank.query("music", k=24, tempo_bpm=150.0)
    assert np.mean([r["tempo_bpm"] for _, r in fast[:5]]) > np.mean([r["tempo_bpm"] for _, r in plain[:5]])
    assert parse_tempo("a tune at 96 bpm") == 96 and parse_tempo("something slow") == 66 and parse_tempo("hello") is None
    assert parse_meter("in 6/8 please") == "6/8" and parse_meter("a waltz") == "3/4" and parse_meter("x") is None


def test_pentatonic_rack_gets_pentatonic_seeds():
    anchors, _ = build_anchors(PENTATONIC5, AnchorConfig(count=8, max_tunes_read=60, handmade_share_max=1.0), progress=False)
    assert anchors and all(n in PENTATONIC5 for a in anchors for n in a.seed_notes)


def test_transposition_keeps_intervals_and_fits_the_rack():
    phrase = (67, 71, 74, 72)  # G4 B4 D5 C5: a G major fragment above the rack
    fitted = transpose_onto(phrase, DIATONIC7)
    assert fitted is not None and np.array_equal(np.diff(fitted), np.diff(phrase))
    assert all(60 <= m <= 71 for m in fitted)
    assert transpose_onto((60, 72), DIATONIC7) is None  # an octave does not fit a one-octave rack
    assert transpose_onto((60, 61, 62), DIATONIC7) is None  # chromatic


def test_playability_tags():
    slow = playability(("C4", "E4", "G4"), (1.0, 1.0, 1.0), 60.0, DIATONIC7, 133.0)
    assert slow.playable and slow.max_leap_semitones == 4 and slow.notes_per_s == pytest.approx(1.0)
    dense = playability(("C4", "D4", "E4", "F4"), (0.25,) * 4, 160.0, DIATONIC7, 133.0)
    assert not dense.playable and "too_dense" in dense.tags()
    assert not playability(("C4", "C5"), (1, 1), 60.0, DIATONIC7, 133.0).in_range


def test_style_rules():
    assert style_for("reel", "major", 4, False) == "energetic"
    assert style_for("jig", "major", 4, False) == "joyful"
    assert style_for("hornpipe", "major", 4, False) == "playful"
    assert style_for("reel", "minor", 4, False) == "dramatic"
    assert style_for("liebes - lied, leid, klage", "major", 3, False) == "sad"
    assert style_for("religioeses lied", "major", 3, False) == "solemn"
    assert style_for("jig", "dorian", 3, False) == "mysterious"
    assert style_for("liebes - lied", "major", 3, False) == "peaceful"
    assert key_name(9, "minor") == "A minor" and key_name(14, "major") == "D major"


GOOD_PLAN = {
    "intent": "create",
    "style": "energetic",
    "tempo_bpm": 120,
    "meter": "4/4",
    "key": "C major",
    "human_seed": ["E4", "G4", "A4", "G4"],
    "robot_role": "accompaniment",
    "available_notes": ["C4", "D4", "E4", "G4", "A4"],
    "max_latency_ms": 500,
    "hand_assignment": "alternate",
    "dynamics": "f",
}


@pytest.mark.parametrize(
    "change, field",
    [
        ({"tempo_bpm": "fast"}, "tempo_bpm"),
        ({"tempo_bpm": 999}, "tempo_bpm"),
        ({"robot_role": "soloist"}, "robot_role"),
        ({"human_seed": ["E4", "H2"]}, "human_seed"),
        ({"meter": "four"}, "meter"),
        ({"dynamics": "loud"}, "dynamics"),
        ({"available_notes": []}, "available_notes"),
        ({"surprise": 1}, "surprise"),
    ],
)
def test_plan_validation_names_the_bad_field(change, field):
    assert validate_plan(GOOD_PLAN).tempo_bpm == 120.0
    with pytest.raises(PlanValidationError, match=f"plan.{field}"):
        validate_plan({**GOOD_PLAN, **change})
    missing = dict(GOOD_PLAN)
    del missing["key"]
    with pytest.raises(PlanValidationError, match="plan.key"):
        validate_plan(missing)


def test_the_bank_ships_an_onnx_embedder_equal_to_the_torch_model(small_bank, tmp_path):
    import subprocess
    import sys

    from cocreation.anchors.embedding import OnnxEmbedder, embed

    root, _ = small_bank
    bank = AnchorBank.load(root)
    assert isinstance(bank.embedder, OnnxEmbedder)
    assert json.loads((root / "bank.json").read_text())["embedder"]["max_abs_error_vs_torch"] <= 1e-5
    texts = ["a sad, slow, mournful lament", "x", "an energetic answer at 150 bpm in 6/8 " * 40]  # the last is truncated to 256 tokens
    np.testing.assert_allclose(bank.embedder(texts), embed(texts), atol=1e-5)
    assert bank.embedder([]).shape == (0, 384)
    # a query in a fresh process does not import torch
    code = f"import sys; from cocreation.anchors.bank import AnchorBank; AnchorBank.load({str(root)!r}).query('calm'); print('torch' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "False"
    with pytest.raises(FileNotFoundError, match="no model.onnx"):
        OnnxEmbedder(tmp_path)
