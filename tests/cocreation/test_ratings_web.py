"""The rating page: who may rate (links, CSRF, sessions), what is kept (order, playback, axes,
no loss across processes), what leaks (nothing), through Flask's test client; and a real session
of two raters in headless Chromium with a server restart in the middle."""

import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from cocreation.ratings.schemas import AXES
from cocreation.ratings.served_audio import LEAD_IN_MAX_S
from cocreation.ratings.study import KEY_FILE, RATINGS_FILE, rater_tokens, read_table
from cocreation.ratings.web import COOKIE, create_app, make_server, rater_links
from tests.helpers import make_study

CONDITIONS = ("anchored/gmp", "unanchored/diffusion")
SCREENSHOT = Path(__file__).resolve().parents[2] / "docs" / "rating-page.png"
CLIP_S = 0.3  # short clips: "played to its end" costs the tests 0.05 s a clip


@pytest.fixture
def study(tmp_path):
    return make_study(
        tmp_path, CONDITIONS, 2, ["alice", "bob"], seconds=CLIP_S, brief="instruction: play something happy · seed C4 E4 G4", seeds=True
    )


def _open(client, study, rater):
    return client.get(f"/r/{rater_tokens(study)[rater]}", follow_redirects=True)


def _field(html: str, name: str) -> str:
    return html.split(f'name="{name}" value="')[1].split('"')[0]


def _play(client, clip: str, wait_s: float = CLIP_S + LEAD_IN_MAX_S - 0.24) -> None:
    """Download the clip's audio (every byte: the page counts what went out) and wait for most of it to play."""
    answer = client.get(f"/audio/{clip}")
    assert answer.status_code == 200 and answer.data
    time.sleep(wait_s)


def _rate(client, html: str, value: int = 50, play: bool = True, **override):
    clip = _field(html, "clip_id")
    if play:
        _play(client, clip)
    return client.post(
        "/rate", data={"csrf": _field(html, "csrf"), "clip_id": clip, "played": "1", **{a: str(value) for a in AXES}, **override}
    )


def test_a_rater_gets_in_only_through_their_own_secret_link(study):
    client = create_app(study).test_client()
    assert "Open the personal link" in client.get("/").text and client.get("/api/progress").status_code == 403
    assert client.post("/login", data={"rater_id": "alice"}).status_code in (404, 405)  # no login by a guessable id
    assert client.get("/r/not-a-token").status_code == 403
    page = _open(client, study, "bob")
    assert page.status_code == 200 and 'id="position">1<' in page.text
    cookie = client.get_cookie(COOKIE)
    assert cookie.http_only and cookie.same_site == "Strict"
    assert len(rater_tokens(study)["alice"]) >= 32 and rater_tokens(study)["alice"] != rater_tokens(study)["bob"]
    assert (study / "private" / "raters.json").stat().st_mode & 0o077 == 0
    links = rater_links(study, "http://example:8766/")
    assert links["bob"] == f"http://example:8766/r/{rater_tokens(study)['bob']}"


def test_a_submission_lands_once_and_the_next_clip_follows(study):
    client = create_app(study).test_client()
    page = _open(client, study, "alice")
    first = _field(page.text, "clip_id")
    page = _rate(client, page.text, 70)
    assert page.status_code == 200 and 'id="saved"' in page.text and _field(page.text, "clip_id") != first
    rows = read_table(study, RATINGS_FILE).to_pylist()
    assert {(r["rater_id"], r["clip_id"], r["axis"], r["score"], r["source"]) for r in rows} == {
        ("alice", first, a, 70.0, "human") for a in AXES
    }
    assert client.get("/api/progress").get_json() == {"done": 1, "total": 4, "next_clip": _field(page.text, "clip_id")}


@pytest.mark.parametrize(
    "field, value, message", [("novelty", "101", "outside"), ("intent", "abc", "expected a number"), ("coherence", "", "expected a number")]
)
def test_invalid_scores_are_shown_and_nothing_is_written(study, field, value, message):
    client = create_app(study).test_client()
    page = _open(client, study, "alice")
    reply = _rate(client, page.text, **{field: value})
    assert reply.status_code == 400 and "not saved" in reply.text and message in reply.text
    assert read_table(study, RATINGS_FILE).num_rows == 0 and _field(reply.text, "clip_id") == _field(page.text, "clip_id")


def test_the_assigned_order_is_enforced(study):
    client = create_app(study).test_client()
    page = _open(client, study, "alice")
    order = [
        a["clip_id"]
        for a in sorted(read_table(study, "blind/assignments.parquet").to_pylist(), key=lambda a: a["position"])
        if a["rater_id"] == "alice"
    ]
    assert _field(page.text, "clip_id") == order[0]
    skip = client.post("/rate", data={"csrf": _field(page.text, "csrf"), "clip_id": order[2], "played": "1", **dict.fromkeys(AXES, "50")})
    assert skip.status_code == 400 and "not your next clip" in skip.text
    assert client.get(f"/audio/{order[2]}").status_code == 404  # a later clip cannot even be fetched
    _rate(client, page.text)
    again = client.post("/rate", data={"csrf": _field(page.text, "csrf"), "clip_id": order[0], "played": "1", **dict.fromkeys(AXES, "50")})
    assert again.status_code == 400 and "not your next clip" in again.text
    assert read_table(study, RATINGS_FILE).num_rows == len(AXES)


def test_a_clip_must_be_played_to_its_end_before_it_is_rated(tmp_path):
    study = make_study(tmp_path, CONDITIONS, 1, ["alice"], seconds=2.0)
    client = create_app(study).test_client()
    page = _open(client, study, "alice")
    assert _rate(client, page.text, play=False).status_code == 400  # never fetched
    clip = _field(page.text, "clip_id")
    _play(client, clip, wait_s=0.0)
    early = _rate(client, page.text, play=False)
    assert early.status_code == 400 and "play the clip to its end" in early.text
    unplayed = _rate(client, page.text, play=False, played="0")
    assert unplayed.status_code == 400 and read_table(study, RATINGS_FILE).num_rows == 0
    assert 'addEventListener("ended"' in page.text and 'id="submit"' in page.text  # the page enables the button on the audio's end


def test_every_form_needs_the_sessions_csrf_token(study):
    client, other = create_app(study).test_client(), create_app(study).test_client()
    page = _open(client, study, "alice")
    other_page = _open(other, study, "bob")
    clip = _field(page.text, "clip_id")
    _play(client, clip)
    for token in ("", _field(other_page.text, "csrf")):
        forged = client.post("/rate", data={"csrf": token, "clip_id": clip, "played": "1", **dict.fromkeys(AXES, "50")})
        assert forged.status_code == 403 and "security token" in forged.text
    assert client.post("/logout", data={}).status_code == 403
    assert read_table(study, RATINGS_FILE).num_rows == 0


def test_logout_ends_the_session_and_a_restart_keeps_it(study):
    client = create_app(study).test_client()
    page = _open(client, study, "bob")
    page = _rate(client, page.text, 40)
    restarted = create_app(study).test_client()  # a new server process, the same browser cookie
    restarted.set_cookie(COOKIE, client.get_cookie(COOKIE).value)
    resumed = restarted.get("/rate")
    assert resumed.status_code == 200 and 'id="position">2<' in resumed.text
    stolen = client.get_cookie(COOKIE).value
    assert client.post("/logout", data={"csrf": _field(page.text, "csrf")}).status_code == 200
    thief = create_app(study).test_client()
    thief.set_cookie(COOKIE, stolen)
    assert thief.get("/rate").status_code == 302 and thief.get("/api/progress").status_code == 403


def test_nothing_the_page_sends_orders_the_clips_by_condition(study):
    client = create_app(study).test_client()
    page = _open(client, study, "alice")
    conditions = set(read_table(study, KEY_FILE).column("condition").to_pylist())
    texts = [page.text, client.get("/api/progress").text, client.get("/").text]
    assert not any(c in t or c.replace("/", "_") in t for c in conditions for t in texts)
    for path in (
        "/key/key.parquet",
        "/audio/../key/key.parquet",
        "/static/../key/key.parquet",
        f"/audio/{KEY_FILE}",
        "/private/raters.json",
    ):
        assert client.get(path).status_code == 404
    audio = client.get(f"/audio/{_field(page.text, 'clip_id')}")
    assert audio.status_code == 200 and audio.data[:4] == b"RIFF"
    assert "ETag" not in audio.headers and "Last-Modified" not in audio.headers and audio.headers["Cache-Control"] == "no-store"
    clip = _field(page.text, "clip_id")
    seed = client.get(f"/seed/{clip}")  # the session's seed phrase, beside the response, with the same headers
    assert 'id="seed"' in page.text and seed.status_code == 200 and seed.data[:4] == b"RIFF" and seed.data != audio.data
    assert "ETag" not in seed.headers and "Last-Modified" not in seed.headers
    others = [c for c in read_table(study, "blind/clips.parquet").column("clip_id").to_pylist() if c != clip]
    assert all(client.get(f"/seed/{c}").status_code == 404 for c in others)  # only the current clip's seed
    assert len({p.stat().st_mtime for p in (study / "audio").iterdir()}) == 1  # one modification time for every file
    assert create_app(study).test_client().get(f"/audio/{_field(page.text, 'clip_id')}").status_code == 404  # no session


WRITER = """
import datetime as dt, sys, time
from cocreation.ratings.schemas import AXES
from cocreation.ratings.study import append_ratings
study, rater, start, clips = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4:]
while time.time() < start:  # both writers begin together
    time.sleep(0.001)
for clip in clips:
    now = dt.datetime.now(dt.UTC)
    append_ratings(study, [{"rater_id": rater, "clip_id": clip, "axis": a, "score": 50.0, "time": now, "source": "human"} for a in AXES])
"""


def test_two_processes_writing_at_once_lose_no_rating(study):
    clips = read_table(study, "blind/clips.parquet").column("clip_id").to_pylist()
    start = time.time() + 4.0
    writers = [subprocess.Popen([sys.executable, "-c", WRITER, str(study), rater, str(start), *clips]) for rater in ("alice", "bob")]
    assert [w.wait(120) for w in writers] == [0, 0]
    rows = read_table(study, RATINGS_FILE).to_pylist()
    assert len(rows) == 2 * len(clips) * len(AXES) == len({(r["rater_id"], r["clip_id"], r["axis"]) for r in rows})


def _browser_available() -> bool:
    return shutil.which("chromedriver") is not None and (shutil.which("chromium") or shutil.which("chromium-browser")) is not None


def _serve(study):
    server = make_server(study, "127.0.0.1", 0)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.port}"


def _rate_in_browser(driver, value: int) -> None:
    """Play the current clip to its end, move every slider to `value`, save, wait for the next page."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support import expected_conditions
    from selenium.webdriver.support.wait import WebDriverWait

    submit = driver.find_element(By.ID, "submit")
    assert not submit.is_enabled()  # nothing can be saved before the clip has played
    driver.execute_script("document.getElementById('clip').play()")
    WebDriverWait(driver, 30).until(lambda d: d.find_element(By.ID, "played").get_attribute("value") == "1")
    for slider in driver.find_elements(By.CSS_SELECTOR, "input[type=range]"):
        slider.send_keys(Keys.HOME)
        slider.send_keys(*[Keys.RIGHT] * value)
    assert submit.is_enabled()
    submit.click()
    WebDriverWait(driver, 60).until(expected_conditions.staleness_of(submit))


@pytest.mark.skipif(
    not _browser_available() and not os.environ.get("COPOLICY_REQUIRE_BROWSER"), reason="needs chromium + chromedriver (apt)"
)
def test_two_raters_complete_the_study_in_a_headless_browser_across_a_restart(study, tmp_path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions
    from selenium.webdriver.support.wait import WebDriverWait

    options = webdriver.ChromeOptions()
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-dev-shm-usage",
        "--window-size=900,900",
        "--autoplay-policy=no-user-gesture-required",
        "--disable-background-networking",
        "--disable-component-update",
        "--no-first-run",
    ):
        options.add_argument(flag)
    options.binary_location = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = webdriver.Chrome(options=options, service=Service(shutil.which("chromedriver")))
    shot = tmp_path / "rating-page.png"
    server, base = _serve(study)
    try:
        tokens = rater_tokens(study)
        driver.get(f"{base}/r/{tokens['alice']}")
        for k in range(2):
            assert driver.find_element(By.ID, "position").text == str(k + 1)
            if k == 1:
                driver.save_screenshot(str(shot))
            _rate_in_browser(driver, 30 + k)
        server.shutdown()
        server.server_close()
        server, base = _serve(study)  # restarted on another port: the session cookie is the host's, kept on disk by the study
        driver.get(f"{base}/rate")
        assert driver.find_element(By.ID, "position").text == "3"
        for k in range(2, 4):
            _rate_in_browser(driver, 30 + k)
        assert "all 4 clips are rated" in driver.find_element(By.ID, "finished").text
        logout = driver.find_element(By.ID, "logout")
        logout.click()
        WebDriverWait(driver, 60).until(expected_conditions.staleness_of(logout))
        assert "logged out" in driver.find_element(By.ID, "error").text
        driver.get(f"{base}/rate")
        assert "Open the personal link" in driver.find_element(By.ID, "welcome").text  # the session ended with the logout
        driver.get(f"{base}/r/{tokens['bob']}")
        for k in range(4):
            _rate_in_browser(driver, 60 + k)
        assert "all 4 clips are rated" in driver.find_element(By.ID, "finished").text
    finally:
        driver.quit()
        server.shutdown()
    rows = read_table(study, RATINGS_FILE).to_pylist()
    assert len(rows) == 2 * 4 * len(AXES) == len({(r["rater_id"], r["clip_id"], r["axis"]) for r in rows})
    assert {r["score"] for r in rows if r["rater_id"] == "bob"} == {60.0, 61.0, 62.0, 63.0}
    assert shot.stat().st_size > 10_000
    if os.environ.get("COPOLICY_WRITE_SCREENSHOT"):
        SCREENSHOT.parent.mkdir(exist_ok=True)
        shutil.copyfile(shot, SCREENSHOT)
    summary = subprocess.run(
        [sys.executable, "-m", "copolicy.cli", "ratings", "summary", "--study", str(study)], capture_output=True, text=True
    )
    assert summary.returncode == 0, f"ratings summary: rc {summary.returncode}\n{summary.stderr[-3000:]}"
    for condition in CONDITIONS:
        assert condition in summary.stdout
    assert "n=4 (2 clips, 2 raters)" in summary.stdout and "agreement, human raters: intent" in summary.stdout


def test_sessions_expire_and_a_link_opened_many_times_keeps_the_file_small(study, monkeypatch):
    import json

    from cocreation.ratings import web

    app = create_app(study)
    first = app.test_client()
    _open(first, study, "alice")
    for _ in range(30):
        _open(app.test_client(), study, "alice")
    sessions = json.loads((study / web.SESSIONS_FILE).read_text())
    assert sum(s["rater"] == "alice" for s in sessions.values()) == web.SESSIONS_PER_RATER
    assert first.get("/rate").status_code == 302  # the oldest session ended: back to the welcome page
    later = app.test_client()
    page = _open(later, study, "alice")
    assert 'id="position">1<' in page.text
    clock = time.time() + web.SESSION_LIFETIME_S + 1
    monkeypatch.setattr(web.time, "time", lambda: clock)
    assert later.get("/rate").status_code == 302 and later.get("/api/progress").status_code == 403  # expired
    assert 'id="position">1<' in _open(later, study, "alice").text  # the link opens a new one, progress kept


def test_a_damaged_sessions_file_is_a_clear_error_at_start_and_a_503_while_serving(study, capsys):
    from cocreation.ratings import web
    from cocreation.ratings.study import StudyFileError
    from copolicy.cli import main

    app = create_app(study)
    client = app.test_client()
    _open(client, study, "alice")
    (study / web.SESSIONS_FILE).write_text("{not json")
    answer = client.get("/rate")
    assert answer.status_code == 503 and "sessions.json is damaged" in answer.text and str(study) not in answer.text
    assert "sessions.json: damaged" in capsys.readouterr().err
    with pytest.raises(StudyFileError, match=r"private/sessions.json: damaged .*delete it"):
        create_app(study)
    assert main(["ratings", "serve", "--study", str(study), "--port", "0"]) == 2
    assert "sessions.json: damaged" in capsys.readouterr().err


@pytest.mark.parametrize("command", [["ratings", "serve", "--study", "x"], ["serve"]])
def test_a_port_outside_0_65535_is_refused(command, capsys):
    from copolicy.cli import main

    with pytest.raises(SystemExit) as exit_:
        main([*command, "--port", "99999"])
    assert exit_.value.code == 2 and "expected a TCP port in 0-65535" in capsys.readouterr().err


def test_a_port_in_use_is_one_line_naming_the_address(study, capsys):
    from copolicy.cli import main

    server = make_server(study, port=0)
    try:
        assert main(["ratings", "serve", "--study", str(study), "--port", str(server.port)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"--port {server.port}: cannot listen there" in err
    finally:
        server.server_close()


def _form(html: str, value: int = 50) -> dict:
    return {"csrf": _field(html, "csrf"), "clip_id": _field(html, "clip_id"), "played": "1", **{a: str(value) for a in AXES}}


def test_playback_means_bytes_sent_a_head_or_a_partial_download_counts_for_nothing(study):
    client = create_app(study).test_client()
    page = _open(client, study, "alice")
    clip = _field(page.text, "clip_id")
    head = client.head(f"/audio/{clip}")
    size = int(head.headers["Content-Length"])
    assert head.status_code == 200 and head.headers["Accept-Ranges"] == "bytes"
    time.sleep(CLIP_S + LEAD_IN_MAX_S)
    assert client.post("/rate", data=_form(page.text)).status_code == 400  # a HEAD started no timer
    first = client.get(f"/audio/{clip}", headers={"Range": f"bytes=0-{size // 2 - 1}"})
    assert first.status_code == 206 and len(first.data) == size // 2 and first.headers["Content-Range"] == f"bytes 0-{size // 2 - 1}/{size}"
    time.sleep(CLIP_S + LEAD_IN_MAX_S)
    assert client.post("/rate", data=_form(page.text)).status_code == 400  # half the audio is not the clip
    rest = client.get(f"/audio/{clip}", headers={"Range": f"bytes={size // 2}-"})
    assert rest.status_code == 206 and first.data + rest.data == client.get(f"/audio/{clip}").data
    assert client.get(f"/audio/{clip}", headers={"Range": f"bytes={size}-"}).status_code == 416
    saved = client.post("/rate", data=_form(page.text))
    assert saved.status_code == 200 and 'id="saved"' in saved.text  # every byte went out, and the clip's time has passed
