"""`copolicy cocreate`: every planner x policy performs every session; a blinded panel rates it.

Output (`out/`): `plans.json` (each planner's structured plan and response per session),
`clips/<policy>/<planner>/<session>.flac` + `.json` (the heard clip and its per-note execution
rows; finished clips are kept, so a run resumes), `study/` (the rating study of
`cocreation.ratings`: anonymised audio, blind clip and assignment tables, the key, ratings),
`panel.json` (each computational listener's weights, bias and noise), `summary.json` (condition
x axis mean, bootstrap 95% CI, n, and the panel's validity checks). Conditions are
"<policy>|<planner>|<kind>"; every condition has the same clips (one per session of its kind).
The validity controls (`cocreation.controls`) are clips of the same study under the
policy "control:<name>" (`clips/control/<name>/...`), rated blind with everything else. Human ratings imported into `study/` with
`copolicy ratings import` enter the same summary (source "human"). The controls of the
`validity_sessions` sets (no policy performs those) form a second blinded study,
`validity_study/`, rated by the same panel; the validity checks pool both studies' proxy ratings.
"""

from __future__ import annotations

import datetime as dt
import json
import sys
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from cocreation.config import CONTROLS, CocreateConfig
from cocreation.controls import CONTROL_PREFIX, clean_strikes, control_notes
from cocreation.features import features
from cocreation.listeners import AXES_BY_KIND, HEARINGS, Brief, make_panel, robot_part
from cocreation.perform import human_events, perform, reachability, scene_notes, synthesize_clip
from cocreation.sessions import Session, SessionSet, load_sessions
from cocreation.validity import validity_summary
from evaluation.config import RolloutConfig
from evaluation.worker_pool import spawn_pool
from infra.atomic import atomic_open, atomic_write_json
from pipeline.sim.config import WorldConfig
from pipeline.sim.scene import Scene, Vibration, sample_scene, tube_frequencies_hz
from pipeline.teleop.config import TeleopConfig

PROXY_SOURCE = "proxy:computational-listeners-v1"
CALIBRATION_STUDY = "validity_study"
POLICY_LABELS = {
    "gmp": "GMP (ours)",
    "diffusion": "Diffusion Policy",
    "bc_resnet": "BC (RH20T-style)",
    "bc_tokens": "DROID-adapted BC",
    "gp2e": "ManiSkill2-1st (GP2E)",
    "expert": "scripted expert (reference)",
    **{f"{CONTROL_PREFIX}{c}": f"control: {c}" for c in CONTROLS},
}


@dataclass(frozen=True)
class PlannedSession:
    """One session as planned by one planner: the session, its scene and reachability, the planner, the plan and
    the response N^r, the human's notes and onsets (s) and when the response starts (s)."""

    session: Session
    index: int
    scene: Scene
    reachable: dict[str, list[bool]]  # arm -> per tube, IK-reachable in this scene (computed once per session)
    planner: str
    response: dict  # NotePlan.to_dict()
    human_notes: tuple[str, ...]
    human_onsets_s: tuple[float, ...]
    response_start_s: float
    meter_beats: float
    plan: dict
    speech: dict | None = None  # Transcript.to_dict() when the instruction was spoken


def session_scene(world: WorldConfig, sessions: SessionSet, i: int, session: Session) -> Scene:
    """Session i's scene: rack pose, lighting, camera jitter and detuning drawn from
    SeedSequence([seed, i]); occluded / vibrating tubes as the session file says."""
    rng = np.random.default_rng(np.random.SeedSequence([sessions.seed, i]))
    scene = sample_scene(world.rack, world.randomization, world.sound.detune_cents_max, rng)
    notes = world.rack.notes
    for name in (*session.occluded, *session.vibrating):
        if name not in notes:
            raise ValueError(f"session {session.id!r}: {name} is not a tube of the rack {list(notes)}")
    vib = tuple(
        Vibration(
            notes.index(n),
            float(rng.uniform(*world.randomization.vibration_deg)),
            float(rng.uniform(0, 180)),
            float(rng.uniform(0, 2 * np.pi)),
        )
        for n in session.vibrating
    )
    return Scene(
        scene.rack_offset_m,
        scene.rack_yaw_deg,
        scene.light_intensity,
        scene.light_offset_m,
        scene.camera_offset_m,
        scene.camera_lookat_offset_m,
        tuple(sorted(notes.index(n) for n in session.occluded)),
        vib,
        scene.detune_cents,
    )


def _parser(name: str, bank_dir: Path, anchors_config):
    from cocreation.anchors.bank import AnchorBank
    from cocreation.planner.parsers import AnchoredParser, UnanchoredParser

    return AnchoredParser(AnchorBank.load(bank_dir, anchors_config)) if name == "anchored" else UnanchoredParser()


def human_part(session: Session, bar_beats: float, response_start_beats: float, response_end_beats: float) -> list[tuple[str, float]]:
    """(note, onset beats) of the human: the seed from beat 0; in concerto sessions the human keeps
    playing the line (repeated every whole number of bars) under the response until it ends."""
    onsets = list(np.concatenate([[0.0], np.cumsum(session.seed_beats)[:-1]]))
    human = [(n, float(b)) for n, b in zip(session.seed_notes, onsets)]
    if session.kind == "concerto":
        span = float(np.ceil(sum(session.seed_beats) / bar_beats) * bar_beats)
        start = response_start_beats
        while start < response_end_beats - 1e-9:
            human += [(n, float(start + b)) for n, b in zip(session.seed_notes, onsets) if start + b < response_end_beats - 1e-9]
            start += span
    return human


def plan_sessions(
    sessions: SessionSet, world: WorldConfig, teleop: TeleopConfig, planners: tuple[str, ...], bank_dir: Path, anchors_config
) -> list[PlannedSession]:
    """Every session of `sessions` planned by each of `planners`, on its own scene (seeded by the set), with the
    response N^r."""
    from cocreation.planner.request import PlanRequest
    from cocreation.planner.variation import _beats_per_bar, respond
    from pipeline.music.plan import NotePlan

    out = []
    parsers = {p: _parser(p, bank_dir, anchors_config) for p in planners}
    recognizer = None
    for i, session in enumerate(sessions.sessions):
        scene = session_scene(world, sessions, i, session)
        notes = scene_notes(world, scene)
        reach = reachability(world, scene, teleop)
        unreachable = tuple(n for k, n in enumerate(notes) if not (reach["left"][k] or reach["right"][k]))
        instruction, speech = session.instruction, None
        if session.instruction_audio is not None:
            from cocreation.speech.recognize import SpeechRecognizer, transcribe_file

            recognizer = recognizer or SpeechRecognizer()
            speech = transcribe_file(session.instruction_audio, recognizer).to_dict()
            instruction = speech["text"]
        request = PlanRequest(
            instruction, session.seed_notes, session.seed_beats, notes, session.occluded, session.vibrating, unreachable, session.tempo_bpm
        )
        for name, parser in parsers.items():
            parsed = parser.parse(request)
            response = respond(parsed.plan, session.seed_notes, session.seed_beats).plan
            response = NotePlan(response.notes, response.tempo_bpm, response.meter, sessions.lead_in_s)
            beat_s = 60.0 / response.tempo_bpm
            bar = _beats_per_bar(response.meter)
            start_beats = min(n.onset_beats for n in response.notes)
            human = human_part(session, bar, start_beats, max(n.onset_beats + n.duration_beats for n in response.notes))
            out.append(
                PlannedSession(
                    session,
                    i,
                    scene,
                    reach,
                    name,
                    response.to_dict(),
                    tuple(n for n, _ in human),
                    tuple(sessions.lead_in_s + b * beat_s for _, b in human),
                    sessions.lead_in_s + start_beats * beat_s,
                    bar,
                    parsed.plan.to_dict(),
                    speech,
                )
            )
    return out


def _clip_path(out: Path, policy: str, planner: str, session_id: str) -> Path:
    """<out>/clips/<policy or control/NAME>/<planner>/<session>: a clip's stem (add .flac / .json)."""
    if policy.startswith(CONTROL_PREFIX):
        return out / "clips" / "control" / policy[len(CONTROL_PREFIX) :] / planner / session_id
    return out / "clips" / policy / planner / session_id


def _clip_stem(out: Path, policy: str, planned: PlannedSession) -> Path:
    return _clip_path(out, policy, planned.planner, planned.session.id)


def _key_brief(listener_brief: str) -> Brief:
    """The computational listeners' Brief from a key row's `listener_brief` JSON (its `session` dropped)."""
    return Brief(**{k: tuple(v) if isinstance(v, list) else v for k, v in json.loads(listener_brief).items() if k != "session"})


@dataclass(frozen=True)
class _Job:
    policy: str
    checkpoint: str | None
    planned: tuple[PlannedSession, ...]
    out: str
    world: WorldConfig
    teleop: TeleopConfig
    rollout: RolloutConfig


def _perform_policy(job: _Job) -> int:
    """Perform every planned session with one policy (in a worker process); returns clips written."""
    import torch

    from evaluation.controller_spec import ControllerSpec
    from pipeline.music.plan import NotePlan

    torch.set_num_threads(1)
    spec = ControllerSpec("expert") if job.policy == "expert" else ControllerSpec("policy", job.checkpoint, job.policy)
    controller = spec.build(job.teleop)
    written = 0
    for planned in job.planned:
        stem = _clip_stem(Path(job.out), job.policy, planned)
        if stem.with_suffix(".json").exists():
            continue
        response = NotePlan.from_dict(planned.response)
        human = human_events(planned.human_notes, list(planned.human_onsets_s), scene_notes(job.world, planned.scene))
        seed = int(np.random.SeedSequence([planned.index, len(planned.planner)]).generate_state(1)[0])
        torch.manual_seed(seed % 2**31)
        audio, rows = perform(controller, job.world, job.teleop, planned.scene, response, human, planned.reachable, seed, job.rollout)
        _write_clip(
            stem,
            audio,
            job.world.physics.audio_rate_hz,
            {"policy": job.policy, "planner": planned.planner, "session": planned.session.id, "notes": rows},
        )
        written += 1
    return written


def _write_clip(stem: Path, audio: np.ndarray, sample_rate: int, info: dict) -> None:
    """<stem>.flac (16-bit) and <stem>.json (`info` + duration_s), both written atomically; the JSON
    last, so its presence marks a finished clip."""
    import soundfile as sf

    with atomic_open(stem.with_suffix(".flac"), "wb") as handle:
        sf.write(handle, audio, sample_rate, format="FLAC", subtype="PCM_16")
    atomic_write_json(stem.with_suffix(".json"), {**info, "duration_s": len(audio) / sample_rate})


def available_tubes(planned: PlannedSession, rack_notes: tuple[str, ...]) -> tuple[str, ...]:
    """Tubes the planner could use in this session: reachable by an arm, neither occluded nor vibrating."""
    blocked = set(planned.session.occluded) | set(planned.session.vibrating)
    return tuple(
        n for k, n in enumerate(rack_notes) if (planned.reachable["left"][k] or planned.reachable["right"][k]) and n not in blocked
    )


SEED_TEMPO_BPM = 100.0  # the seed phrase's tempo in its own player where the session leaves the tempo to the planner
SEED_LEAD_S = 0.5


def _seed_stem(out: Path, session: Session) -> Path:
    return out / "clips" / "seed" / session.id


def render_seeds(planned: list[PlannedSession], world: WorldConfig, out: Path) -> None:
    """The human's seed phrase of every session alone, as the rating page plays it beside each
    response: clean strikes at the session's tempo (`SEED_TEMPO_BPM` where the planner chooses),
    one file per session whatever the planner, so it is the same for every condition (kept if present)."""
    for p in {p.session.id: p for p in planned}.values():
        stem = _seed_stem(out, p.session)
        if stem.with_suffix(".json").exists():
            continue
        beat_s = 60.0 / (p.session.tempo_bpm or SEED_TEMPO_BPM)
        onsets = SEED_LEAD_S + beat_s * np.concatenate([[0.0], np.cumsum(p.session.seed_beats)[:-1]])
        events = human_events(p.session.seed_notes, [float(t) for t in onsets], scene_notes(world, p.scene))
        audio = synthesize_clip(events, world, p.scene, SEED_LEAD_S, np.random.default_rng([p.index, 77]))
        _write_clip(stem, audio, world.physics.audio_rate_hz, {"session": p.session.id, "seed_notes": list(p.session.seed_notes)})


def render_controls(planned: list[PlannedSession], controls: tuple[str, ...], world: WorldConfig, out: Path) -> None:
    """Every validity control for every planned session: clean strikes of the control's robot part
    and the session's human part, one synthesis, written like a performed clip (kept if present)."""
    from pipeline.music.plan import NotePlan

    for p in planned:
        rack = scene_notes(world, p.scene)
        response = NotePlan.from_dict(p.response)
        human = human_events(p.human_notes, list(p.human_onsets_s), rack)
        for name in controls:
            stem = _clip_stem(out, f"{CONTROL_PREFIX}{name}", p)
            if stem.with_suffix(".json").exists():
                continue
            rng = np.random.default_rng([p.index, CONTROLS.index(name), len(p.planner)])
            notes = control_notes(name, response, p.session.seed_notes, p.session.seed_beats, available_tubes(p, rack), rng)
            audio = synthesize_clip(
                human + clean_strikes(notes, rack), world, p.scene, response.lead_in_s, np.random.default_rng([p.index, 99])
            )
            _write_clip(
                stem,
                audio,
                world.physics.audio_rate_hz,
                {
                    "policy": f"{CONTROL_PREFIX}{name}",
                    "planner": p.planner,
                    "session": p.session.id,
                    "robot_part": [asdict(n) for n in notes],
                },
            )


def brief_of(planned: PlannedSession, world: WorldConfig) -> Brief:
    """What the computational listeners score a performance of `planned` against."""
    return Brief(
        planned.session.kind,
        planned.session.intended_style,
        planned.session.seed_notes,
        planned.session.seed_beats,
        planned.response["tempo_bpm"],
        planned.meter_beats,
        planned.response_start_s,
        planned.human_notes,
        planned.human_onsets_s,
        scene_notes(world, planned.scene),
        tuple(float(f) for f in tube_frequencies_hz(world.rack, planned.scene)),
    )


def rate_study(study: Path, raters: int, panel_seed: int) -> list[dict]:
    """Every computational listener rates its assigned clips, each against the clip's full brief
    (from the key: a proxy is not a blinded human). A listener's noise is drawn per clip from
    (panel seed, listener, the clip's audio hash), so the scores depend neither on the secret
    clip ids nor on the presentation order."""
    import pyarrow.parquet as pq

    from cocreation.ratings.study import ASSIGNMENTS_FILE, CLIPS_FILE, KEY_FILE, append_ratings
    from pipeline.music.transcribe import load_audio

    panel = make_panel(raters, panel_seed)
    key = {r["clip_id"]: r for r in pq.read_table(study / KEY_FILE).to_pylist()}
    clips = {
        r["clip_id"]: {
            **r,
            "listener_brief": key[r["clip_id"]]["listener_brief"],
            "sha": key[r["clip_id"]]["source_sha256"],
            "analysis_path": key[r["clip_id"]]["analysis_path"],
        }
        for r in pq.read_table(study / CLIPS_FILE).to_pylist()
    }
    cache: dict[str, dict] = {}
    assignments = sorted(pq.read_table(study / ASSIGNMENTS_FILE).to_pylist(), key=lambda a: (a["rater_id"], a["position"]))
    rows = []
    t0 = dt.datetime(2026, 1, 1, tzinfo=dt.UTC)
    for listener in panel:
        for a in (x for x in assignments if x["rater_id"] == listener.rater_id):
            clip = clips[a["clip_id"]]
            rng = np.random.default_rng([panel_seed, int(listener.rater_id.split("-")[1]), int(clip["sha"][:12], 16)])
            brief = _key_brief(clip["listener_brief"])
            if a["clip_id"] not in cache:
                audio, sr = load_audio(study / clip["analysis_path"])  # the unmodified clip, not the served copy
                cache[a["clip_id"]] = features(robot_part(audio, sr, brief), brief)
            for axis, score in listener.rate(cache[a["clip_id"]], brief.kind, rng).items():
                rows.append(
                    {
                        "rater_id": listener.rater_id,
                        "clip_id": a["clip_id"],
                        "axis": axis,
                        "score": round(score, 2),
                        "time": t0 + dt.timedelta(seconds=a["position"]),
                        "source": PROXY_SOURCE,
                    }
                )
    append_ratings(study, rows, where="computational panel")
    return [listener.to_dict() for listener in panel]


def _calibration_ratings(study: Path) -> tuple[list[dict], dict[str, str]]:
    """(proxy rating rows, clip id -> condition) of the calibration study, its clip ids qualified by
    the study's folder name so they cannot meet the main study's."""
    import pyarrow.parquet as pq

    from cocreation.ratings.study import KEY_FILE, RATINGS_FILE

    condition_of = {f"{study.name}/{r['clip_id']}": r["condition"] for r in pq.read_table(study / KEY_FILE).to_pylist()}
    rows = [
        {**r, "clip_id": f"{study.name}/{r['clip_id']}"}
        for r in pq.read_table(study / RATINGS_FILE).to_pylist()
        if r["source"] == PROXY_SOURCE
    ]
    return rows, condition_of


def summarize_study(study: Path, n_boot: int, seed: int, calibration: Path | None = None) -> dict:
    """Condition x axis cells and, per (policy, planner, kind), AVG over all its ratings; the
    validity checks over the controls of `study` and, when given, of the `calibration` study."""
    import pyarrow.parquet as pq

    from cocreation.ratings.aggregate import agreement_per_axis, bootstrap_mean_ci, summarize
    from cocreation.ratings.study import KEY_FILE, RATINGS_FILE

    cells = [asdict(c) for c in summarize(study, n_boot, seed)]
    condition_of = {r["clip_id"]: r["condition"] for r in pq.read_table(study / KEY_FILE).to_pylist()}
    ratings = pq.read_table(study / RATINGS_FILE).to_pylist()
    averages = []
    for condition in sorted(set(condition_of.values())):
        scores = np.array([r["score"] for r in ratings if condition_of[r["clip_id"]] == condition])
        if len(scores):
            mean, low, high = bootstrap_mean_ci(scores, n_boot, seed)
            policy, planner, kind = condition.split("|")
            averages.append(
                {
                    "condition": condition,
                    "policy": policy,
                    "planner": planner,
                    "kind": kind,
                    "axis": "AVG",
                    "mean": mean,
                    "ci_low": low,
                    "ci_high": high,
                    "n_ratings": len(scores),
                    "n_clips": sum(1 for c in condition_of.values() if c == condition),
                    "n_raters": len({r["rater_id"] for r in ratings if condition_of[r["clip_id"]] == condition}),
                }
            )
    for c in cells:
        c["policy"], c["planner"], c["kind"] = c["condition"].split("|")
    sources = sorted({r["source"] for r in ratings})
    proxy, proxy_condition = [r for r in ratings if r["source"] == PROXY_SOURCE], condition_of
    if calibration is not None:
        more, more_condition = _calibration_ratings(calibration)
        proxy, proxy_condition = proxy + more, {**condition_of, **more_condition}
    validity = validity_summary(proxy, proxy_condition, n_boot, seed)
    return {"cells": cells, "averages": averages, "sources": sources, "agreement_alpha": agreement_per_axis(study), "validity": validity}


def _human_ratings(study: Path) -> tuple[list[dict], dict[str, str]]:
    """(non-proxy ratings of an existing study, each with the (condition, audio hash) of its clip
    instead of the clip's secret id; the raters' link tokens), to carry over to a rebuilt study."""
    import pyarrow.parquet as pq

    from cocreation.ratings.study import KEY_FILE, RATINGS_FILE, rater_tokens

    if not (study / RATINGS_FILE).exists():
        return [], {}
    key = {r["clip_id"]: (r["condition"], r["source_sha256"]) for r in pq.read_table(study / KEY_FILE).to_pylist()}
    rows = [{**r, "clip": key[r["clip_id"]]} for r in pq.read_table(study / RATINGS_FILE).to_pylist() if r["source"] != PROXY_SOURCE]
    return rows, rater_tokens(study)


def _carried_over(study: Path, kept: list[dict]) -> list[dict]:
    """The kept human ratings on the rebuilt study's ids: a clip whose audio is unchanged keeps its ratings."""
    import pyarrow.parquet as pq

    from cocreation.ratings.study import KEY_FILE

    new_id = {(r["condition"], r["source_sha256"]): r["clip_id"] for r in pq.read_table(study / KEY_FILE).to_pylist()}
    out = [{k: v for k, v in {**r, "clip_id": new_id.get(r["clip"])}.items() if k != "clip"} for r in kept]
    dropped = sum(r["clip_id"] is None for r in out)
    if dropped:
        print(f"cocreate: {dropped} human ratings not carried over (their clips' audio changed)", file=sys.stderr)
    return [r for r in out if r["clip_id"] is not None]


def study_claims(study: Path, executions: list[dict], n_boot: int, seed: int) -> dict:
    """The co-creation claims and the expert-consistency check (`cocreation.claims`) from
    the study's computational ratings; `executions` say which performances struck every note."""
    import pyarrow.parquet as pq

    from cocreation.claims import clip_scores, cocreation_claims
    from cocreation.ratings.study import KEY_FILE, RATINGS_FILE

    key = pq.read_table(study / KEY_FILE).to_pylist()
    condition_of = {r["clip_id"]: r["condition"] for r in key}
    session_of = {r["clip_id"]: json.loads(r["listener_brief"])["session"] for r in key}
    proxy = [r for r in pq.read_table(study / RATINGS_FILE).to_pylist() if r["source"] == PROXY_SOURCE]
    clean = {(e["policy"], e["planner"], e["session"]): e["struck_ok"] == e["notes"] for e in executions}
    return cocreation_claims(
        clip_scores(proxy, condition_of, session_of), clean, POLICY_LABELS, "computational raters (proxy)", n_boot, seed
    )


def study_hearing(out: Path, executions: list[dict]) -> dict[str, list[dict]]:
    """Each hearing's recall on every clean performance, by performer and musical context
    (`cocreation.hearing`), under its `summary_key`: the struck notes come from the
    clip's own log, what is heard from each hearing's transcription of its audio against its brief
    (each clip read once); a heard note counts as heard-not-struck when no contact of the
    performance (a strike or a clink, the log's `sounded`) and no human note sounded it."""
    import pyarrow.parquet as pq

    from cocreation.hearing import heard_by_context, heard_not_struck, hearing_table
    from cocreation.ratings.study import KEY_FILE
    from pipeline.music.transcribe import load_audio

    study = out / "study"
    clean = {(e["policy"], e["planner"], e["session"]) for e in executions if e["struck_ok"] == e["notes"]}
    clips: dict[str, list] = {h.summary_key: [] for h in HEARINGS}
    for row in sorted(pq.read_table(study / KEY_FILE).to_pylist(), key=lambda r: r["condition"]):
        policy, planner, _ = row["condition"].split("|")
        session_id = json.loads(row["listener_brief"])["session"]
        if (policy, planner, session_id) not in clean:
            continue
        brief = _key_brief(row["listener_brief"])
        audio, sr = load_audio(study / row["analysis_path"])  # the unmodified clip, not the served copy
        log = json.loads(_clip_path(out, policy, planner, session_id).with_suffix(".json").read_text())
        struck = [(n["planned_s"] + (n["timing_error_s"] or 0.0), n["pitch"]) for n in log["notes"]]
        human = list(zip(brief.human_onsets_s, brief.human_notes, strict=True))
        sounded = [(t, note) for n in log["notes"] for t, note in n["sounded"]] + human
        for hearing in HEARINGS:
            heard = robot_part(audio, sr, brief, hearing=hearing)
            clips[hearing.summary_key].append((policy, heard_by_context(struck, heard, human), heard_not_struck(heard, sounded)))
    return {key: hearing_table(rows) for key, rows in clips.items()}


def known_strike_hearing(planned: list[PlannedSession], world: WorldConfig) -> list[dict]:
    """Each hearing's recall on the study's own plans performed by construction, every strike
    known (`cocreation.hearing_bench`; one rendition a planned session, seeded by it):
    one `hearing_table` row per hearing of `listeners.HEARINGS`, its name in `hearing` and the
    summary key of its table on the study's clips in `summary_key`."""
    from cocreation.hearing_bench import hearing as known_hearing
    from cocreation.hearing_bench import performed_plan

    clips = [
        performed_plan(p, brief_of(p, world), world, np.random.default_rng([p.index, len(p.planner), 53]), f"{p.session.id}|{p.planner}")
        for p in planned
    ]
    return [
        {
            **known_hearing(clips, lambda a, sr, b, h=h: robot_part(a, sr, b, hearing=h), "known strikes"),
            "hearing": h.name,
            "summary_key": h.summary_key,
        }
        for h in HEARINGS
    ]


def resummarize(out: Path, bootstrap: int, panel_seed: int) -> dict:
    """Recompute summary.json after `copolicy ratings import` added human ratings to out/study."""
    summary = json.loads((Path(out) / "summary.json").read_text())
    calibration = Path(out) / CALIBRATION_STUDY
    summary.update(summarize_study(Path(out) / "study", bootstrap, panel_seed, calibration if calibration.exists() else None))
    summary.update(study_claims(Path(out) / "study", summary["executions"], bootstrap, panel_seed))
    atomic_write_json(Path(out) / "summary.json", summary)
    return summary


def _clip_spec(out: Path, policy: str, planned: PlannedSession, world: WorldConfig):
    """The rating study's entry for one written clip: its audio, duration, condition
    "<policy>|<planner>|<kind>", the kind's axes, the brief raters see (only what every condition
    of the session shares: the instruction, the kind, the seed and the instrument; the planners'
    tempo, metre and response start differ, so they are not shown) and the full brief the
    computational listeners score against (kept in the key)."""
    from cocreation.ratings.study import ClipSpec

    stem = _clip_stem(out, policy, planned)
    session = planned.session
    shown = {
        "instruction": session.instruction,
        "kind": session.kind,
        "seed_notes": list(session.seed_notes),
        "instrument": list(world.rack.notes),
    }
    listener = {**asdict(brief_of(planned, world)), "session": session.id}
    seed = _seed_stem(out, session)
    return ClipSpec(
        str(stem.with_suffix(".flac")),
        f"{policy}|{planned.planner}|{session.kind}",
        json.dumps(shown),
        AXES_BY_KIND[session.kind],
        json.dumps(listener),
        str(seed.with_suffix(".flac")) if seed.with_suffix(".json").exists() else "",
        group=session.id,  # every policy, planner and control of a session: one served length and size
    )


def _calibration_study(
    config: CocreateConfig, world: WorldConfig, teleop: TeleopConfig, bank_dir: Path, anchors_config, study_ids: set[str], out: Path
) -> Path | None:
    """The controls of every `config.validity_sessions` session (planned like the study's), as their
    own blinded study rated by the same panel; None when there are no such sets."""
    import shutil

    from cocreation.ratings.study import create_study

    if not config.validity_sessions:
        return None
    planned = [
        p
        for name in config.validity_sessions
        for p in plan_sessions(
            load_sessions(name).limited(config.max_sessions_per_kind), world, teleop, config.planners, bank_dir, anchors_config
        )
    ]
    shared = sorted({p.session.id for p in planned} & study_ids)
    if shared:
        raise ValueError(f"cocreate.validity_sessions: sessions {shared} are also in the study's set {config.sessions!r}")
    render_controls(planned, config.controls, world, out)
    render_seeds(planned, world, out)
    study = out / CALIBRATION_STUDY
    if study.exists():
        shutil.rmtree(study)
    clips = [_clip_spec(out, f"{CONTROL_PREFIX}{c}", p, world) for c in config.controls for p in planned]
    create_study(study, clips, [f"proxy-{i:02d}" for i in range(config.raters)])
    rate_study(study, config.raters, config.panel_seed)
    return study


def run_cocreate(
    config: CocreateConfig,
    world: WorldConfig,
    teleop: TeleopConfig,
    rollout: RolloutConfig,
    bank_dir: Path,
    anchors_config,
    out: Path,
    progress: bool = True,
    force: bool = False,
) -> dict:
    """The whole study into `out` (resumable): every session planned by each planner
    (`plans.json`), performed by each policy, the controls and seeds rendered, the blinded study
    rated by the proxy panel (human ratings of a previous study kept), the calibration study,
    and `summary.json` (returned)."""
    from infra.outputs import own_output

    out = own_output(out, "cocreate", inputs=[bank_dir], force=force)
    sessions = load_sessions(config.sessions).limited(config.max_sessions_per_kind)
    planned = plan_sessions(sessions, world, teleop, config.planners, bank_dir, anchors_config)
    _write_plans(out, planned)
    jobs = _performance_jobs(config, planned, out, world, teleop, rollout)
    _perform_all(jobs, config.workers, out, progress)
    render_controls(planned, config.controls, world, out)
    render_seeds(planned, world, out)
    study = _rated_study(config, [job.policy for job in jobs], planned, world, out)
    calibration = _calibration_study(config, world, teleop, bank_dir, anchors_config, {p.session.id for p in planned}, out)
    summary = summarize_study(study, config.bootstrap, config.panel_seed, calibration)
    executions = _executions(out, jobs, planned)
    summary.update(
        {
            "proxy": True,
            "raters": config.raters,
            "panel_seed": config.panel_seed,
            "checkpoint_seed": config.checkpoint_seed,
            "sessions": [s.id for s in sessions.sessions],
            "validity_sessions": list(config.validity_sessions),
            "axes_by_kind": AXES_BY_KIND,
            "executions": executions,
            "policy_labels": POLICY_LABELS,
            "controls": list(config.controls),
            **study_claims(study, executions, config.bootstrap, config.panel_seed),
            **study_hearing(out, executions),
            "hearing_known": known_strike_hearing(planned, world),
        }
    )
    atomic_write_json(out / "summary.json", summary)
    return summary


def _write_plans(out: Path, planned: list[PlannedSession]) -> None:
    """`plans.json`: each planned session's planner, plan, response (and the spoken instruction)."""
    atomic_write_json(
        out / "plans.json",
        [
            {
                "session": p.session.id,
                "planner": p.planner,
                "plan": p.plan,
                "response": p.response,
                **({"instruction_speech": p.speech} if p.speech else {}),
            }
            for p in planned
        ],
    )


def _performance_jobs(
    config: CocreateConfig, planned: list[PlannedSession], out: Path, world: WorldConfig, teleop: TeleopConfig, rollout: RolloutConfig
) -> list[_Job]:
    """One job a policy of `config.policies` (the expert has no checkpoint), each performing every planned session."""
    from training.registry import policy_spec

    jobs = []
    for policy in config.policies:
        checkpoint = None
        if policy != "expert":
            checkpoint = str(Path(config.checkpoints_dir) / policy_spec(policy).trained_as / str(config.checkpoint_seed))
        jobs.append(_Job(policy, checkpoint, tuple(planned), str(out), world, teleop, rollout))
    return jobs


def _perform_all(jobs: list[_Job], workers: int, out: Path, progress: bool) -> None:
    """Run the jobs, in `workers` processes when there are several; a finished clip is kept, so a rerun resumes."""
    from tqdm import tqdm

    bar = tqdm(total=len(jobs), desc="cocreate policies", unit="policy", disable=not progress)
    if workers == 1 or len(jobs) <= 1:
        for job in jobs:
            _perform_policy(job)
            bar.update()
    else:
        with spawn_pool(min(workers, len(jobs))) as pool:
            try:
                for _ in pool.map(_perform_policy, jobs):
                    bar.update()
            except BrokenProcessPool:
                raise RuntimeError(
                    f"a performing worker process died (killed, or crashed in native code); the clips finished so far are kept in {out} "
                    "and the same command resumes from them"
                ) from None
    bar.close()


def _rated_study(config: CocreateConfig, policies: list[str], planned: list[PlannedSession], world: WorldConfig, out: Path) -> Path:
    """`out/study` rebuilt from the clips of every policy and control, rated by the proxy panel
    (`panel.json`); the human ratings and rater tokens of the previous study are carried over."""
    import shutil

    from cocreation.ratings.study import append_ratings, create_study, study_created

    study = out / "study"
    kept, tokens = _human_ratings(study)
    created = study_created(study) if kept else None  # the human ratings carried over are no older than the first build
    if study.exists():  # the proxy ratings are regenerated, the human ratings kept
        shutil.rmtree(study)
    clips = [_clip_spec(out, policy, p, world) for policy in policies + [f"{CONTROL_PREFIX}{c}" for c in config.controls] for p in planned]
    create_study(study, clips, [f"proxy-{i:02d}" for i in range(config.raters)] + list(config.human_raters), tokens, created)
    atomic_write_json(out / "panel.json", {"source": PROXY_SOURCE, "listeners": rate_study(study, config.raters, config.panel_seed)})
    if kept:
        append_ratings(study, _carried_over(study, kept), where="human ratings kept from the previous study")
    return study


def _executions(out: Path, jobs: list[_Job], planned: list[PlannedSession]) -> list[dict]:
    """Per policy and planned session: the notes planned and those struck as planned (from each clip's log)."""
    executions = []
    for job in jobs:
        for p in planned:
            info = json.loads(_clip_stem(out, job.policy, p).with_suffix(".json").read_text())
            executions.append(
                {
                    "policy": job.policy,
                    "planner": p.planner,
                    "kind": p.session.kind,
                    "session": p.session.id,
                    "notes": len(info["notes"]),
                    "struck_ok": sum(n["success"] for n in info["notes"]),
                }
            )
    return executions
