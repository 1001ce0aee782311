import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from cocreation.config import CocreateConfig
from cocreation.features import features
from cocreation.listeners import AXES_BY_KIND, Brief, make_panel
from cocreation.ratings.study import KEY_FILE, RATINGS_FILE
from cocreation.sessions import load_sessions
from infra.config_loading import ConfigError
from pipeline.music.plan import NotePlan
from tests.helpers import cocreate_on_small_bank


def test_builtin_sessions_cover_both_kinds_and_bad_files_name_the_field(tmp_path):
    sessions = load_sessions("default")
    assert {s.kind for s in sessions.sessions} == {"semantic", "concerto"} and len(sessions.sessions) == 8
    assert [s.id for s in sessions.limited(1).sessions] == ["sem-joyful", "con-peaceful"]
    bad = tmp_path / "s.yaml"
    bad.write_text(
        "name: x\nseed: 1\nsessions: [{id: a, kind: opera, instruction: hi, intended_style: sad, seed_notes: [C4], seed_beats: [1]}]\n"
    )
    with pytest.raises(ConfigError, match="s.yaml.*kind must be one of"):
        load_sessions(bad)


@pytest.mark.parametrize("name", ["heldout", "check", "check2"])
def test_the_held_out_and_confirmation_sessions_share_no_session_seed_or_wording_with_the_other_sets(name):
    sets = {n: load_sessions(n) for n in ("default", "heldout", "check", "check2")}
    new = sets[name]
    assert new.name == name and len(new.sessions) == 8
    for other_name, other in sets.items():
        if other_name == name:
            continue
        assert new.seed != other.seed
        assert {s.intended_style for s in new.sessions} == {s.intended_style for s in other.sessions}  # the same styles, new material
        assert not {s.id for s in new.sessions} & {s.id for s in other.sessions}
        assert not {s.instruction for s in new.sessions} & {s.instruction for s in other.sessions}
        assert not {(s.seed_notes, s.seed_beats) for s in new.sessions} & {(s.seed_notes, s.seed_beats) for s in other.sessions}


def _brief(**kw):
    base = {
        "kind": "semantic",
        "intended_style": "joyful",
        "seed_notes": ("C4", "E4", "G4", "E4"),
        "seed_beats": (1.0, 1.0, 1.0, 1.0),
        "tempo_bpm": 120.0,
        "meter_beats": 4.0,
        "response_start_s": 2.5,
        "human_notes": ("C4", "E4", "G4", "E4"),
        "human_onsets_s": (0.5, 1.0, 1.5, 2.0),
        "instrument": ("C4", "D4", "E4", "F4", "G4", "A4", "B4"),
        "instrument_hz": (261.6, 293.7, 329.6, 349.2, 392.0, 440.0, 493.9),
    }
    return Brief(**{**base, **kw})


def test_listener_features_reward_a_performed_response_over_silence():
    brief = _brief()
    played = [
        (2.5 + 0.5 * k, n) for k, n in enumerate(["C4", "E4", "A4", "G4", "F4", "E4", "D4", "C4"])
    ]  # the seed's opening varied, then a stepwise cadence
    good, silent = features(played, brief), features([], brief)
    assert all(v == 0.0 for v in silent.values())
    assert good["fullness"] == 1.0 and good["key_fit"] == 1.0 and good["timing"] > 0.9 and good["style_match"] > 0.5
    assert good["novelty"] > 0.9 and good["overlap"] > 0.5 and good["variety"] > 0.5
    late = features([(t + 0.15 * (-1) ** k, n) for k, (t, n) in enumerate(played)], brief)
    drone = features([(2.5 + 0.5 * k, "C4") for k in range(8)], brief)
    assert late["timing"] < 0.3 and late["rhythm"] < good["rhythm"] and drone["variety"] == 0.0 and drone["motif"] == 0.0
    panel = make_panel(10, seed=0)
    assert len({listener.bias for listener in panel}) == 10 and make_panel(10, 0) == panel
    rng = np.random.default_rng(0)
    for listener in panel:
        scores, zero = listener.rate(good, "semantic", rng), listener.rate(silent, "semantic", rng)
        assert set(scores) == set(AXES_BY_KIND["semantic"]) and all(0 <= v <= 100 for v in scores.values())
        assert np.mean(list(scores.values())) > np.mean(list(zero.values())) + 30


def test_a_replay_of_the_seed_is_no_new_material_even_half_heard_and_a_scatter_shares_less_of_its_pitches():
    from cocreation.listeners import GATE_FLOOR, answer_gate

    brief = _brief()
    echo = [(2.5 + 0.5 * k, n) for k, n in enumerate(brief.seed_notes)]
    half_heard = echo[1:3]  # the listener missed the first and the last note of the playback
    answer = [
        (2.5 + 0.5 * k, n) for k, n in enumerate(["C4", "E4", "A4", "G4", "F4", "E4", "D4", "C4"])
    ]  # varied: half the seed, then new notes
    scatter = [(2.5 + 0.5 * k, n) for k, n in enumerate(["B4", "D4", "A4", "F4", "B4", "A4", "D4", "F4"])]
    f = {name: features(part, brief) for name, part in (("echo", echo), ("half", half_heard), ("answer", answer), ("scatter", scatter))}
    assert f["echo"]["copy"] == 1.0 and f["half"]["copy"] == 1.0 and f["echo"]["novelty"] == 0.0 and f["half"]["novelty"] == 0.0
    assert f["answer"]["copy"] < 0.7 and f["answer"]["novelty"] > 0.0
    assert f["echo"]["overlap"] == 1.0 and f["scatter"]["overlap"] == 0.0 and 0.3 < f["answer"]["overlap"] < 1.0
    gate = {name: answer_gate(v) for name, v in f.items()}
    assert gate["answer"] == 1.0 and gate["scatter"] == GATE_FLOOR and gate["echo"] == gate["half"] < 0.5


def test_novelty_is_relation_beyond_chance_so_random_lines_score_low():
    """E-060: a tent on the raw edit distance gave a random line on a 7-tube rack ~0.4; relative to
    chance (r = d / d_chance) a random line is near r = 1 and scores near 0."""
    from cocreation.features import chance_distance

    brief = _brief()
    answer = [(2.5 + 0.5 * k, n) for k, n in enumerate(["C4", "E4", "A4", "G4", "F4", "E4", "D4", "C4"])]
    rng = np.random.default_rng(3)
    scatters = [[(2.5 + 0.5 * k, str(n)) for k, n in enumerate(rng.choice(brief.instrument, 8))] for _ in range(40)]
    novelty = [features(part, brief)["novelty"] for part in scatters]
    assert features(answer, brief)["novelty"] > 0.9 and np.mean(novelty) < 0.25, np.mean(novelty)
    seed_steps = tuple(brief.instrument.index(n) for n in brief.seed_notes)
    assert 0.7 < chance_distance(seed_steps, 8, 7) < 0.95 and chance_distance(seed_steps, 8, 7) == chance_distance(seed_steps, 8, 7)


@pytest.mark.heavy
def test_cocreate_grid_builds_a_blinded_balanced_study_rated_by_the_proxy_panel(
    world_config, teleop_config, small_bank, tiny_checkpoint, tmp_path
):
    from cocreation.study import PROXY_SOURCE

    (tmp_path / "ckpts" / "gmp").mkdir(parents=True)
    (tmp_path / "ckpts" / "gmp" / "0").symlink_to(tiny_checkpoint)
    config = CocreateConfig(
        policies=("gmp", "expert"),
        checkpoints_dir=str(tmp_path / "ckpts"),
        max_sessions_per_kind=1,
        workers=1,
        bootstrap=100,
        controls=("planned_clean", "silence"),
    )
    out = tmp_path / "cc"
    summary = cocreate_on_small_bank(config, world_config, teleop_config, small_bank, out)
    key = pq.read_table(out / "study" / KEY_FILE).to_pylist()
    conditions = {k["condition"] for k in key}
    assert conditions == {
        f"{p}|{q}|{k}"
        for p in ("gmp", "expert", "control:planned_clean", "control:silence")
        for q in ("anchored", "unanchored")
        for k in ("semantic", "concerto")
    }
    assert all(sum(k["condition"] == c for k in key) == 1 for c in conditions)  # equal clips per condition
    clips = pq.read_table(out / "study" / "blind" / "clips.parquet").to_pylist()
    assert all(
        "gmp" not in c["audio_path"] and "expert" not in c["brief"] and "control" not in c["audio_path"] + c["brief"] for c in clips
    )  # nothing rater-facing names the condition
    kind_of = {k["clip_id"]: k["condition"].split("|")[2] for k in key}
    by_session: dict[str, set[str]] = {}
    for c in clips:
        brief = json.loads(c["brief"])
        assert set(brief) == {"instruction", "kind", "seed_notes", "instrument"}  # no planner's tempo, metre or response start
        assert tuple(c["axes"]) == AXES_BY_KIND[kind_of[c["clip_id"]]]
        by_session.setdefault(brief["instruction"], set()).add(c["brief"])
    assert all(len(b) == 1 for b in by_session.values())  # every condition of a session shows the same brief
    seeds = {}
    for c in clips:
        seeds.setdefault(json.loads(c["brief"])["instruction"], set()).add(c["seed_audio_path"])
    assert all(len(s) == 1 and None not in s for s in seeds.values())  # one seed phrase per session, beside every condition's clip
    assert len({s for v in seeds.values() for s in v}) == len(seeds)
    assert all(json.loads(k["listener_brief"])["tempo_bpm"] > 0 for k in key)  # the proxy's full brief stays in the key
    ratings = pq.read_table(out / "study" / RATINGS_FILE).to_pylist()
    assert len(ratings) == 10 * len(key) * 3 and {r["source"] for r in ratings} == {PROXY_SOURCE}
    assert summary["proxy"] is True and len(summary["averages"]) == len(conditions)
    claims = {c["claim"]: c for c in summary["claims"]}
    anchoring = claims["Anchored planner rated above the unanchored one (GMP performing)"]
    assert anchoring["n_pairs"] == 2 and anchoring["source"] == "computational raters (proxy)" and len(anchoring["ci95"]) == 2
    assert {k["policy"] for k in summary["consistency"]} <= {"gmp"}  # the expert is the reference, never checked against itself
    expert_notes = [e for e in summary["executions"] if e["policy"] == "expert"]
    assert all(e["struck_ok"] == e["notes"] > 0 for e in expert_notes)  # the reference performs every planned note
    hearing = {h["performer"]: h for h in summary["hearing"]}
    clean_expert = sum(e["policy"] == "expert" for e in expert_notes)
    assert hearing["expert"]["clips"] == clean_expert and hearing["expert"]["struck"] == sum(e["notes"] for e in expert_notes)
    assert 0.0 < hearing["expert"]["recall"] <= 1.0  # the listeners hear some, never more than, the expert's struck notes
    avg = {a["condition"]: a["mean"] for a in summary["averages"]}
    assert avg["expert|anchored|semantic"] > avg["gmp|anchored|semantic"]  # an untrained policy's misses reach the listeners
    assert json.loads((out / "panel.json").read_text())["source"] == PROXY_SOURCE
    cells = {(c["control"], c["group"]): c for c in summary["validity"]["cells"]}
    assert cells[("planned_clean", "answer")]["mean"] > cells[("silence", "answer")]["mean"] and cells[("silence", "answer")]["mean"] <= 5
    assert (
        any(c["name"] == "answer: planned_clean > off_beat" for c in summary["validity"]["checks"]) is False
    )  # only present controls are checked
    from evaluation.reporting.collect import RunData
    from evaluation.reporting.render import cocreation_sections

    sections = {s.title: s for s in cocreation_sections(RunData(cocreate=summary), tmp_path / "figures")}
    titles = list(sections)
    assert titles[0] == "Co-creation performance — computational raters (proxy)" and titles[-1] == "Co-creation: notes struck cleanly"
    panel_hears = "Listener validity: what the panel hears of a clean performance (ringing subtraction)"
    assert titles.index("Listener validity: the checks") < titles.index(panel_hears)
    assert titles.index(panel_hears) < titles.index("Listener validity: what the energy-gain recogniser (E-049) hears of the same clips")
    assert len(sections["Co-creation performance — computational raters (proxy)"].figures) == 3
    heard = sections[panel_hears].table.rows
    assert [row[0] for row in heard] == [
        summary["policy_labels"].get(h["performer"], h["performer"]) for h in summary["hearing_strikes"]
    ] + ["known strikes"]
    planned_notes = sum(len(NotePlan.from_dict(p["response"]).notes) for p in json.loads((out / "plans.json").read_text()))
    assert [k["struck"] for k in summary["hearing_known"]] == [planned_notes, planned_notes]  # both recognisers, the same known strikes
    assert [h["performer"] for h in summary["hearing_strikes"]] == [h["performer"] for h in summary["hearing"]]
    energy_gain = sections["Listener validity: what the energy-gain recogniser (E-049) hears of the same clips"].table.rows
    assert len(energy_gain) == len(summary["hearing"]) + 1
    assert heard[[h["performer"] for h in summary["hearing_strikes"]].index("expert")][1] == str(hearing["expert"]["clips"])
