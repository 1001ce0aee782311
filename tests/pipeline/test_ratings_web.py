"""The rating page: validation, blinding and resume through Flask's test client, and one
scripted rater completing a study in a real headless browser (Debian's chromium + chromedriver)."""

import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from pipeline.ratings.schemas import AXES
from pipeline.ratings.study import KEY_FILE, RATINGS_FILE, read_table
from pipeline.ratings.web import create_app, make_server
from tests.helpers import make_study

CONDITIONS = ("anchored/gmp", "unanchored/diffusion")
SCREENSHOT = Path(__file__).resolve().parents[2] / "docs" / "rating-page.png"


@pytest.fixture
def study(tmp_path):
    return make_study(
        tmp_path, CONDITIONS, 2, ["alice", "bob"], seed=3, seconds=0.5, brief="instruction: play something happy · seed C4 E4 G4 ({i})"
    )


def _login(client, rater):
    return client.post("/login", data={"rater_id": rater}, follow_redirects=True)


def _scores(value=50):
    return {a: str(value) for a in AXES}


def _current_clip(html: str) -> str:
    return html.split('name="clip_id" value="')[1].split('"')[0]


def test_unknown_rater_is_refused_with_a_message(study):
    client = create_app(study, "k").test_client()
    page = _login(client, "mallory")
    assert page.status_code == 403 and "is not a rater of this study" in page.text
    assert client.get("/api/progress").status_code == 403


def test_a_submission_lands_in_the_table_and_the_next_clip_follows(study):
    client = create_app(study, "k").test_client()
    page = _login(client, "alice")
    first = _current_clip(page.text)
    page = client.post("/rate", data={"clip_id": first, **_scores(70)})
    assert page.status_code == 200 and 'id="saved"' in page.text
    assert _current_clip(page.text) != first
    rows = read_table(study, RATINGS_FILE).to_pylist()
    assert {(r["rater_id"], r["clip_id"], r["axis"], r["score"], r["source"]) for r in rows} == {
        ("alice", first, a, 70.0, "human") for a in AXES
    }
    assert client.get("/api/progress").get_json() == {"rater": "alice", "done": 1, "total": 4, "next_clip": _current_clip(page.text)}


@pytest.mark.parametrize(
    "field, value, message", [("novelty", "101", "outside"), ("intent", "abc", "expected a number"), ("coherence", "", "expected a number")]
)
def test_invalid_scores_are_shown_and_nothing_is_written(study, field, value, message):
    client = create_app(study, "k").test_client()
    clip = _current_clip(_login(client, "alice").text)
    page = client.post("/rate", data={"clip_id": clip, **_scores(), field: value})
    assert page.status_code == 400 and "not saved" in page.text and message in page.text
    assert read_table(study, RATINGS_FILE).num_rows == 0
    assert _current_clip(page.text) == clip  # the same clip is asked again


def test_duplicate_and_unassigned_submissions_are_refused(study):
    client = create_app(study, "k").test_client()
    clip = _current_clip(_login(client, "alice").text)
    assert client.post("/rate", data={"clip_id": clip, **_scores()}).status_code == 200
    again = client.post("/rate", data={"clip_id": clip, **_scores()})
    assert again.status_code == 400 and "duplicate rating" in again.text
    stranger = client.post("/rate", data={"clip_id": "clip-00000000", **_scores()})
    assert stranger.status_code == 400 and "is not a clip of this study" in stranger.text
    assert read_table(study, RATINGS_FILE).num_rows == len(AXES)


def test_a_rater_resumes_at_the_first_unrated_clip(study):
    app = create_app(study, "k")
    first_session = app.test_client()
    order = []
    page = _login(first_session, "bob")
    for _ in range(2):
        order.append(_current_clip(page.text))
        page = first_session.post("/rate", data={"clip_id": order[-1], **_scores(40)})
    later = create_app(study, "other-key").test_client()  # a restarted server, a new browser
    page = _login(later, "bob")
    assert 'clip <span id="position">3</span> of <span id="total">4</span>' in page.text
    assert _current_clip(page.text) not in order


def test_the_condition_key_is_never_reachable(study):
    client = create_app(study, "k").test_client()
    page = _login(client, "alice")
    conditions = set(read_table(study, KEY_FILE).column("condition").to_pylist())
    texts = [page.text, client.get("/api/progress").text, client.get("/").text]
    assert not any(c in t or c.replace("/", "_") in t for c in conditions for t in texts)
    for path in ("/key/key.parquet", "/audio/../key/key.parquet", "/static/../key/key.parquet", f"/audio/{KEY_FILE}"):
        assert client.get(path).status_code == 404
    clip = _current_clip(page.text)
    audio = client.get(f"/audio/{clip}")
    assert audio.status_code == 200 and audio.data[:4] == b"RIFF"
    assert create_app(study, "k").test_client().get(f"/audio/{clip}").status_code == 404  # not logged in


def _submit_and_wait(driver, by, element_id: str, timeout_s: float = 60.0) -> None:
    """Click a form's button and wait until the browser has replaced the page (the old button
    goes stale): on a loaded machine the next page can arrive after the click returns."""
    from selenium.webdriver.support import expected_conditions
    from selenium.webdriver.support.wait import WebDriverWait

    button = driver.find_element(by, element_id)
    button.click()
    WebDriverWait(driver, timeout_s).until(expected_conditions.staleness_of(button))


def _browser_available() -> bool:
    return shutil.which("chromedriver") is not None and (shutil.which("chromium") or shutil.which("chromium-browser")) is not None


@pytest.mark.skipif(
    not _browser_available() and not os.environ.get("COPOLICY_REQUIRE_BROWSER"), reason="needs chromium + chromedriver (apt)"
)
def test_a_scripted_rater_completes_the_study_in_a_headless_browser(study, tmp_path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By

    server = make_server(study, "127.0.0.1", 0)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    options = webdriver.ChromeOptions()
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-dev-shm-usage",
        "--window-size=900,820",
        "--autoplay-policy=no-user-gesture-required",
    ):
        options.add_argument(flag)
    options.binary_location = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = webdriver.Chrome(options=options, service=Service(shutil.which("chromedriver")))
    try:
        base = f"http://127.0.0.1:{server.port}"
        driver.get(base + "/")
        driver.find_element(By.ID, "rater_id").send_keys("alice")
        _submit_and_wait(driver, By.ID, "login")
        shot = tmp_path / "rating-page.png"
        for k in range(4):
            assert driver.find_element(By.ID, "position").text == str(k + 1)
            duration = driver.execute_script(
                "const a = document.querySelector('audio'); return new Promise(r => a.readyState >= 1 ? r(a.duration) : a.addEventListener('loadedmetadata', () => r(a.duration)));"
            )
            assert duration == pytest.approx(0.5, abs=0.01)  # the browser decoded the served clip
            if k == 0:
                driver.find_element(By.ID, "novelty").send_keys("150")  # the browser's own range check blocks it
                driver.find_element(By.ID, "submit").click()
                assert driver.find_element(By.ID, "position").text == "1"
                driver.find_element(By.ID, "novelty").clear()
            for i, axis in enumerate(AXES):
                field = driver.find_element(By.ID, axis)
                field.clear()
                field.send_keys(str(20 + 10 * i + k))
            if k == 1:
                driver.save_screenshot(str(shot))
            _submit_and_wait(driver, By.ID, "submit")
        assert "all 4 clips are rated" in driver.find_element(By.ID, "finished").text
    finally:
        driver.quit()
        server.shutdown()
    rows = read_table(study, RATINGS_FILE).to_pylist()
    assert len(rows) == 4 * len(AXES) and {r["rater_id"] for r in rows} == {"alice"}
    assert shot.stat().st_size > 10_000
    if os.environ.get("COPOLICY_WRITE_SCREENSHOT"):
        SCREENSHOT.parent.mkdir(exist_ok=True)
        shutil.copyfile(shot, SCREENSHOT)
    summary = subprocess.run(
        [sys.executable, "-m", "copolicy.cli", "ratings", "summary", "--study", str(study)], capture_output=True, text=True, check=True
    )
    for condition in CONDITIONS:
        assert f"{condition}" in summary.stdout
    assert "n=2 (2 clips, 1 raters)" in summary.stdout and "agreement: not available yet" in summary.stdout
