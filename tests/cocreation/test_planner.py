import http.server
import json
import logging
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cocreation.planner.parsers import (
    AnchoredParser,
    OpenAIParser,
    TransformersParser,
    UnanchoredParser,
    estimate_key,
    intent_from_instruction,
)
from cocreation.planner.prompt import PlanParseError, build_prompt, extract_plan
from cocreation.planner.request import PlanRequest
from cocreation.planner.tiny_qwen2vl import make_tiny_qwen2vl
from cocreation.planner.variation import VariationConfig, motif_similarity, respond
from copolicy.cli import main
from pipeline.music.pitch import note_to_midi
from pipeline.music.structured_plan import validate_plan
from pipeline.sim.config import DIATONIC7, PENTATONIC5

PAPER = PlanRequest("make it joyful", ("C4", "E4", "G4"), (1.0, 1.0, 2.0), DIATONIC7, occluded=("F4",))


def valid_plan_dict(**change):
    base = {
        "intent": "create",
        "style": "joyful",
        "tempo_bpm": 124,
        "meter": "4/4",
        "key": "C major",
        "human_seed": ["C4", "E4", "G4"],
        "robot_role": "accompaniment",
        "available_notes": ["C4", "D4", "E4", "G4", "A4", "B4"],
        "max_latency_ms": 500,
        "hand_assignment": "alternate",
        "dynamics": "mf",
    }
    return {**base, **change}


def test_request_validation():
    assert PAPER.available_notes == ("C4", "D4", "E4", "G4", "A4", "B4")
    with pytest.raises(ValueError, match="occluded"):
        PlanRequest("x", ("C4",), (1.0,), DIATONIC7, occluded=("C6",))
    with pytest.raises(ValueError, match="no tube is available"):
        PlanRequest("x", ("C4",), (1.0,), ("C4", "D4"), occluded=("C4",), vibrating=("D4",))


def test_intent_and_key_helpers():
    assert intent_from_instruction("please echo me") == "echo"
    assert intent_from_instruction("accompany my line") == "accompany"
    assert intent_from_instruction("make it joyful") == "create"
    assert estimate_key(("C4", "E4", "G4")) == "C major" and estimate_key(("A4", "C4", "E4", "A4")) == "A minor"


def test_anchored_parser_uses_the_bank(small_bank):
    from cocreation.anchors.bank import AnchorBank

    result = AnchoredParser(AnchorBank.load(small_bank[0])).parse(
        PlanRequest("a sad slow mournful lament", ("A4", "G4", "E4"), (1, 1, 2), DIATONIC7)
    )
    assert result.plan.style == "sad" and result.backend == "anchored" and len(result.anchor_ids) == 3
    assert result.plan.dynamics == "p" and result.plan.tempo_bpm == 66.0  # 'slow' in the words: the explicit tempo term
    assert "Anchors" in result.prompt and "Motif" in result.prompt and "Task" in result.prompt


def test_unanchored_parser_is_the_same_pipeline_without_the_bank():
    result = UnanchoredParser().parse(PAPER)
    assert result.backend == "unanchored" and result.anchor_ids == () and "Anchors" not in result.prompt
    assert result.plan.style == "joyful" and result.plan.tempo_bpm == 100.0 and result.plan.robot_role == "call_response"
    assert "F4" not in result.plan.available_notes


def test_extract_plan_accepts_json_in_prose_and_rejects_malformed():
    assert extract_plan("Sure! " + json.dumps(valid_plan_dict()) + " Enjoy.").style == "joyful"
    with pytest.raises(PlanParseError, match="no JSON object"):
        extract_plan("I cannot help with that")
    with pytest.raises(PlanParseError, match="not valid JSON"):
        extract_plan("{intent: create,}")
    with pytest.raises(PlanParseError, match="plan.tempo_bpm"):
        extract_plan(json.dumps(valid_plan_dict(tempo_bpm="fast")))


def test_transformers_backend_runs_a_tiny_qwen2vl_and_falls_back_on_malformed_output(tmp_path, caplog):
    path = make_tiny_qwen2vl(tmp_path / "tiny-qwen2vl")
    parser = TransformersParser(path, fallback=UnanchoredParser(), max_new_tokens=12)
    with caplog.at_level(logging.WARNING, logger="copolicy.planner"):
        result = parser.parse(PAPER)
    assert result.backend == "unanchored" and "transformers backend gave no valid plan" in result.fallback_reason
    assert any("no valid plan" in r.message for r in caplog.records)
    validate_plan(result.plan.to_dict())
    with pytest.raises(FileNotFoundError, match="no config.json"):
        TransformersParser(tmp_path / "missing", fallback=UnanchoredParser())


def _png(rng: np.random.Generator, size: int = 128) -> bytes:
    import cv2

    ok, data = cv2.imencode(".png", rng.integers(0, 256, (size, size, 3), dtype=np.uint8))
    assert ok
    return data.tobytes()


def test_transformers_backend_passes_the_frame_to_the_vision_tower(tmp_path, caplog):
    parser = TransformersParser(make_tiny_qwen2vl(tmp_path / "tiny-qwen2vl"), fallback=UnanchoredParser(), max_new_tokens=8)
    seen = []
    parser.model.model.visual.register_forward_hook(lambda module, args, out: seen.append(tuple(args[0].shape)))
    frame = PlanRequest(
        PAPER.instruction,
        PAPER.seed_notes,
        PAPER.seed_durations_beats,
        PAPER.instrument,
        PAPER.occluded,
        frame_png=_png(np.random.default_rng(0)),
    )
    inputs = parser._inputs("intent create", frame)
    assert inputs["image_grid_thw"].tolist() == [[1, 8, 8]]  # a 128 x 128 frame at the tiny processor's pixel budget
    assert (inputs["input_ids"] == parser.model.config.image_token_id).sum() == 16  # 8 x 8 patches, merged 2 x 2
    result = parser.parse(frame)
    assert len(seen) == 1 and seen[0][0] == 64  # the vision tower ran once, on the frame's 64 patches
    validate_plan(result.plan.to_dict())
    parser.parse(PAPER)
    assert len(seen) == 1  # no frame, no image input
    with caplog.at_level(logging.WARNING, logger="copolicy.planner"):
        broken = parser.parse(
            PlanRequest(PAPER.instruction, PAPER.seed_notes, PAPER.seed_durations_beats, PAPER.instrument, frame_png=b"\x89PNG broken")
        )
    assert "frame_png: not a readable image" in broken.fallback_reason


def test_plan_cli_rejects_a_frame_that_is_not_png(tmp_path, capsys):
    bad = tmp_path / "frame.png"
    bad.write_bytes(b"GIF89a")
    code = main(["plan", "--instruction", "calm", "--seed-notes", "C4,E4", "--planner", "unanchored", "--frame", str(bad)])
    assert code == 2 and "not a PNG file" in capsys.readouterr().err


class _Handler(http.server.BaseHTTPRequestHandler):
    reply = ""
    seen: list = []

    def do_POST(self):  # noqa: N802 (http.server API)
        body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
        type(self).seen.append((self.path, body, self.headers.get("Authorization")))
        payload = json.dumps({"choices": [{"message": {"role": "assistant", "content": type(self).reply}}]}).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(payload)))
        self.end_headers()
        self.wfile.write(payload)

    def log_message(self, *args):
        pass


@pytest.fixture
def chat_server():
    server = http.server.HTTPServer(("127.0.0.1", 0), _Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    _Handler.seen = []
    yield server
    server.shutdown()
    server.server_close()


def test_openai_backend_against_a_local_server(chat_server):
    url = f"http://127.0.0.1:{chat_server.server_port}/v1"
    _Handler.reply = "```json\n" + json.dumps(valid_plan_dict(style="playful", robot_role="call_response")) + "\n```"
    request = PlanRequest("make it playful", ("C4", "E4", "G4"), (1, 1, 2), DIATONIC7, occluded=("F4",), frame_png=b"\x89PNG fake")
    result = OpenAIParser(url, "qwen-vl", fallback=UnanchoredParser(), api_key="k", timeout_s=5).parse(request)
    assert result.backend == "openai" and result.plan.style == "playful" and result.fallback_reason is None
    path, body, auth = _Handler.seen[0]
    assert path == "/v1/chat/completions" and auth == "Bearer k" and body["temperature"] == 0
    assert body["messages"][0]["role"] == "system" and body["messages"][1]["content"][1]["image_url"]["url"].startswith(
        "data:image/png;base64,"
    )
    _Handler.reply = '{"intent": "create", "style": 3}'
    fallback = OpenAIParser(url, "qwen-vl", fallback=UnanchoredParser(), timeout_s=5).parse(request)
    assert fallback.backend == "unanchored" and "plan." in fallback.fallback_reason


def test_openai_backend_unreachable_server_falls_back():
    result = OpenAIParser("http://127.0.0.1:9/v1", "m", fallback=UnanchoredParser(), timeout_s=2).parse(PAPER)
    assert result.backend == "unanchored"
    assert any(kind in result.fallback_reason for kind in ("URLError", "ConnectionRefusedError"))


def test_paper_example_gives_a_complementary_response_avoiding_f(small_bank):
    from cocreation.anchors.bank import AnchorBank

    parsed = AnchoredParser(AnchorBank.load(small_bank[0])).parse(PAPER)
    response = respond(parsed.plan, PAPER.seed_notes, PAPER.seed_durations_beats)
    pitches = [n.pitch for n in response.plan.notes]
    assert "F4" not in pitches and tuple(pitches) != PAPER.seed_notes
    assert response.scores["S_nov"] > 0 and response.scores["motif_similarity"] >= 0.5
    top, bottom = (int(x) for x in parsed.plan.meter.split("/"))
    bar = top * 4 / bottom
    downbeats = [n.velocity for n in response.plan.notes if abs(n.onset_beats % bar) < 1e-9]
    others = [n.velocity for n in response.plan.notes if abs(n.onset_beats % bar) >= 1e-9]
    assert downbeats and (not others or min(downbeats) > max(others))  # accented down-beats
    assert min(n.onset_beats for n in response.plan.notes) >= 4.0  # the answer follows the seed


def test_echo_is_the_only_way_to_get_the_seed_back():
    plan = validate_plan(valid_plan_dict(intent="echo", robot_role="echo"))
    response = respond(plan, ("C4", "E4", "G4"), (1.0, 1.0, 2.0))
    assert [n.pitch for n in response.plan.notes] == ["C4", "E4", "G4"] and response.operation == "echo"


STYLES = ["joyful", "energetic", "peaceful", "dramatic", "sad", "playful", "solemn", "mysterious"]


@st.composite
def planning_problems(draw):
    instrument = draw(st.sampled_from([DIATONIC7, PENTATONIC5]))
    blocked = draw(st.lists(st.sampled_from(instrument), max_size=2, unique=True))
    available = [n for n in instrument if n not in blocked]
    seed = tuple(draw(st.lists(st.sampled_from(instrument), min_size=3, max_size=6)))
    durations = tuple(draw(st.lists(st.sampled_from([0.5, 1.0, 1.5, 2.0]), min_size=len(seed), max_size=len(seed))))
    style = draw(st.sampled_from(STYLES))
    tempo = draw(st.integers(60, 150))
    plan = validate_plan(
        valid_plan_dict(style=style, tempo_bpm=tempo, key=estimate_key(seed), human_seed=list(seed), available_notes=available)
    )
    return plan, seed, durations


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(planning_problems())
def test_properties_of_every_response(problem):
    plan, seed, durations = problem
    config = VariationConfig()
    response = respond(plan, seed, durations, config)
    notes = response.plan.notes
    assert notes and all(n.pitch in plan.available_notes for n in notes)  # playable tubes only
    beat = 60.0 / plan.tempo_bpm
    onsets = [n.onset_beats * beat for n in notes]
    assert all(b - a >= config.min_ioi_s - 1e-9 for a, b in zip(onsets, onsets[1:]))  # timing-valid
    for hand in ("left", "right"):
        mine = [n.onset_beats * beat for n in notes if n.hand == hand]
        assert all(b - a >= config.min_arm_interval_s - 1e-9 for a, b in zip(mine, mine[1:]))
    steps = tuple(int(np.argmin([abs(note_to_midi(a) - note_to_midi(p)) for a in plan.available_notes])) for p in seed)
    resp_steps = tuple(plan.available_notes.index(n.pitch) for n in notes)
    assert resp_steps != steps  # never an echo unless asked
    assert motif_similarity(steps, resp_steps) >= config.min_similarity  # the motif stays recognisable
    again = respond(plan, seed, durations, config)
    assert again.to_dict() == response.to_dict()  # deterministic


def test_plan_cli_prints_json_and_writes_midi(tmp_path, capsys):
    import pretty_midi

    midi = tmp_path / "out.mid"
    code = main(
        [
            "plan",
            "--instruction",
            "make it joyful",
            "--seed-notes",
            "C4,E4,G4:2",
            "--occluded",
            "F4",
            "--planner",
            "unanchored",
            "--midi",
            str(midi),
        ]
    )
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["backend"] == "unanchored" and out["plan"]["human_seed"] == ["C4", "E4", "G4"]
    assert all(n["pitch"] != "F4" for n in out["response"]["plan"]["notes"])
    song = pretty_midi.PrettyMIDI(str(midi))
    assert [i.name for i in song.instruments] == ["human seed", "robot response"] and len(song.instruments[0].notes) == 3
    assert main(["plan", "--instruction", "x", "--seed-notes", "C4", "--planner", "openai"]) == 2
    assert "needs --endpoint" in capsys.readouterr().err


def test_prompt_has_the_papers_sections():
    prompt = build_prompt(
        PAPER, [{"style": "joyful", "tempo_bpm": 120.0, "meter": "4/4", "key": "C major", "seed_notes": ["C4"], "expected_plan": "{}"}]
    )
    for section in ("Anchors", "Motif (human seed, note:beats): C4:1 E4:1 G4:2", "Vision", "occluded: F4", "Task: 'make it joyful'"):
        assert section in prompt


def test_plan_cli_takes_the_seed_from_audio(tmp_path, capsys):
    import soundfile as sf

    from pipeline.music.pitch import note_to_hz
    from pipeline.sim.audio import synthesize
    from pipeline.sim.config import SoundConfig
    from pipeline.sim.contacts import ContactEvent

    rng = np.random.default_rng(0)
    events = [
        ContactEvent("strike", "left", k, -1, 0.3 + 0.5 * i, 0.304 + 0.5 * i, 0.02, (0.0, 0.0, 0.0), 0.5, 0.6, False)
        for i, k in enumerate((0, 2, 4))
    ]
    wav = tmp_path / "seed.wav"
    sf.write(wav, synthesize(events, np.array([note_to_hz(n) for n in DIATONIC7]), (), 1.8, SoundConfig(), 22050, rng), 22050)
    assert main(["plan", "--instruction", "answer me", "--seed-audio", str(wav), "--tempo", "120", "--planner", "unanchored"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["plan"]["human_seed"] == ["C4", "E4", "G4"] and out["plan"]["tempo_bpm"] == 120.0


def test_the_plan_service_answers_like_the_cli_and_rejects_bad_requests(small_bank, capsys):
    import urllib.error
    import urllib.request

    from cocreation.anchors.bank import AnchorBank
    from cocreation.planner.service import PlanService, make_server

    service = PlanService(AnchoredParser(AnchorBank.load(small_bank[0])), DIATONIC7)
    server = make_server(service, port=0)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    url = f"http://127.0.0.1:{server.server_address[1]}"

    def post(body: bytes):
        request = urllib.request.Request(f"{url}/plan", data=body, headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(request, timeout=10) as reply:
                return reply.status, json.loads(reply.read())
        except urllib.error.HTTPError as exc:
            return exc.code, json.loads(exc.read())

    try:
        with urllib.request.urlopen(f"{url}/health", timeout=10) as reply:
            assert json.loads(reply.read()) == {"ok": True, "planner": "anchored"}
        body = {"instruction": "make it joyful", "seed_notes": ["C4", "E4", "G4"], "seed_durations_beats": [1, 1, 2], "occluded": ["F4"]}
        status, record = post(json.dumps(body).encode())
        assert status == 200 and record["service_ms"] >= 0
        assert record["response"]["plan"]["notes"] and "F4" not in [n["pitch"] for n in record["response"]["plan"]["notes"]]
        assert (
            main(
                ["plan", "--instruction", "make it joyful", "--seed-notes", "C4,E4,G4:2", "--occluded", "F4", "--bank", str(small_bank[0])]
            )
            == 0
        )
        cli = json.loads(capsys.readouterr().out)
        assert {k: record[k] for k in ("plan", "response", "anchors")} == {k: cli[k] for k in ("plan", "response", "anchors")}
        for bad, field in (
            (b"{", "not valid JSON"),
            (json.dumps({"seed_notes": ["C4"]}).encode(), "instruction"),
            (json.dumps({**body, "occluded": "F4"}).encode(), "occluded"),
            (json.dumps({**body, "tempo_bpm": 1000}).encode(), "tempo_bpm"),
            (json.dumps({**body, "seed_notes": ["H9"]}).encode(), ""),
            (json.dumps({**body, "colour": 1}).encode(), "unknown field"),
            (json.dumps({**body, "tempo_bpm": 0}).encode(), "tempo_bpm"),
            (json.dumps({**body, "seed_durations_beats": [1, 1, -2]}).encode(), "seed_durations_beats"),
            (b"[" * 30_000 + b"]" * 30_000, "nested too deeply"),
        ):
            status, reply = post(bad)
            assert status == 400 and field in reply["error"], (bad, reply)
        status, reply = post(b'{"instruction": "\\ud800", "seed_notes": ["C4"]}')  # a lone surrogate, JSON-escaped
        assert status == 400 and "lone surrogate" in reply["error"]
        started = time.perf_counter()
        status, reply = post(json.dumps({**body, "seed_notes": ["C4"] * 5000, "seed_durations_beats": [1] * 5000}).encode())
        assert status == 413 and "at most 64 notes" in reply["error"] and time.perf_counter() - started < 2.0  # bounded work
        assert post(b" " * (64 * 1024 + 1))[0] == 413
        import http.client

        for length in ("abc", "-1"):
            connection = http.client.HTTPConnection("127.0.0.1", server.server_address[1], timeout=10)
            connection.putrequest("POST", "/plan")
            connection.putheader("Content-Length", length)
            connection.endheaders()
            answer = connection.getresponse()
            assert answer.status == 400 and "Content-Length" in json.loads(answer.read())["error"]
            connection.close()
    finally:
        server.shutdown()
        server.server_close()
