"""The rating page for human experts (`copolicy ratings serve`): a rater logs in with their id,
hears their blinded clips in their assigned order and scores each axis 0–100.

Submissions go through `study.append_ratings` (the validation of `copolicy ratings import`:
unknown rater or clip, unassigned clip, out-of-range score, duplicate → the message is shown on
the page and nothing is written), under a lock so concurrent raters cannot interleave the
table's read-modify-write. A rater who comes back resumes at their first unrated clip. The app
reads only the rater-facing tables (`blind/`, `ratings.parquet`) and serves audio only through
the clip table; the condition key (`key/`) is never opened.
"""

from __future__ import annotations

import datetime as dt
import secrets
import threading
from pathlib import Path

from pipeline.ratings.schemas import AXES, SCORE_RANGE
from pipeline.ratings.study import ASSIGNMENTS_FILE, CLIPS_FILE, RATINGS_FILE, RatingImportError, append_ratings, read_table

AXIS_HELP = {
    "intent": "how well the response follows the instruction",
    "novelty": "how fresh the response sounds, not a copy of the seed",
    "coherence": "how well the response hangs together as music",
    "complementarity": "how well it fits with the human part",
}

PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>copolicy listening study</title>
<style>
body {{ font-family: system-ui, sans-serif; max-width: 42rem; margin: 2rem auto; padding: 0 1rem; color: #222; }}
.error {{ background: #fde8e8; border: 1px solid #d33; padding: .6rem; border-radius: 4px; }}
.note {{ background: #eef6ee; border: 1px solid #4a4; padding: .6rem; border-radius: 4px; }}
label {{ display: block; margin-top: .8rem; font-weight: 600; }} small {{ font-weight: normal; color: #555; }}
input[type=number] {{ width: 5rem; }} audio {{ width: 100%; margin: .8rem 0; }} .brief {{ color: #333; font-style: italic; }}
</style></head><body>
<h1>Listening study</h1>
{body}
</body></html>"""


def _esc(text: str) -> str:
    return str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")


class RatingSite:
    """The study's rater-facing state: clips, each rater's order, and who rated what."""

    def __init__(self, study: Path | str):
        self.study = Path(study)
        clips = read_table(self.study, CLIPS_FILE).to_pylist()
        self.clips = {c["clip_id"]: c for c in clips}
        self.order: dict[str, list[str]] = {}
        for a in sorted(read_table(self.study, ASSIGNMENTS_FILE).to_pylist(), key=lambda a: (a["rater_id"], a["position"])):
            self.order.setdefault(a["rater_id"], []).append(a["clip_id"])
        read_table(self.study, RATINGS_FILE)  # the ratings table must exist before raters write to it
        self.lock = threading.Lock()

    def rated(self, rater: str) -> set[str]:
        """Clips `rater` has scored on every axis."""
        rows = read_table(self.study, RATINGS_FILE).select(["rater_id", "clip_id", "axis"]).to_pylist()
        axes: dict[str, set[str]] = {}
        for r in rows:
            if r["rater_id"] == rater:
                axes.setdefault(r["clip_id"], set()).add(r["axis"])
        return {c for c, a in axes.items() if a >= set(AXES)}

    def next_clip(self, rater: str) -> tuple[str | None, int, int]:
        """(first unrated clip in the rater's order or None, clips done, clips assigned)."""
        done = self.rated(rater)
        order = self.order[rater]
        pending = [c for c in order if c not in done]
        return (pending[0] if pending else None), len(order) - len(pending), len(order)

    def submit(self, rater: str, clip_id: str, scores: dict[str, str]) -> int:
        """Validate and append one clip's scores (form strings) for `rater`; RatingImportError
        (nothing written) names what is wrong."""
        rows = []
        now = dt.datetime.now(dt.UTC)
        for axis in AXES:
            raw = scores.get(axis, "").strip()
            try:
                score = float(raw)
            except ValueError:
                raise RatingImportError(f"{axis}: expected a number in {list(SCORE_RANGE)}, got {raw!r}") from None
            rows.append({"rater_id": rater, "clip_id": clip_id, "axis": axis, "score": score, "time": now, "source": "human"})
        with self.lock:
            return append_ratings(self.study, rows, where="submission")

    def audio_path(self, rater: str, clip_id: str) -> Path | None:
        """The audio of a clip assigned to `rater`, inside the study's audio folder; else None."""
        if clip_id not in self.order.get(rater, ()):
            return None
        path = (self.study / self.clips[clip_id]["audio_path"]).resolve()
        audio_root = (self.study / "audio").resolve()
        return path if path.is_file() and audio_root in path.parents else None


def create_app(study: Path | str, secret_key: str | None = None):
    """The Flask app of the rating page for `study`."""
    from flask import Flask, abort, jsonify, redirect, request, send_file, session, url_for

    site = RatingSite(study)
    app = Flask("copolicy.ratings")
    app.secret_key = secret_key or secrets.token_hex(32)

    def page(body: str, status: int = 200):
        return PAGE.format(body=body), status, {"Content-Type": "text/html; charset=utf-8"}

    def login_form(message: str = "", status: int = 200):
        error = f'<p class="error" id="error">{_esc(message)}</p>' if message else ""
        return page(
            f"""{error}<form method="post" action="/login">
<label for="rater_id">Rater id</label><input id="rater_id" name="rater_id" autofocus required>
<button type="submit" id="login">Start</button></form>""",
            status,
        )

    @app.get("/")
    def index():
        return redirect(url_for("rate")) if session.get("rater") in site.order else login_form()

    @app.post("/login")
    def login():
        rater = request.form.get("rater_id", "").strip()
        if rater not in site.order:
            return login_form(f"rater id {rater!r} is not a rater of this study", 403)
        session["rater"] = rater
        return redirect(url_for("rate"))

    @app.post("/logout")
    def logout():
        session.pop("rater", None)
        return redirect(url_for("index"))

    def rating_form(rater: str, message: str = "", saved: str = "", status: int = 200):
        clip_id, done, total = site.next_clip(rater)
        notice = (f'<p class="error" id="error">{_esc(message)}</p>' if message else "") + (
            f'<p class="note" id="saved">{_esc(saved)}</p>' if saved else ""
        )
        if clip_id is None:
            return page(
                f'{notice}<p id="finished">Thank you, {_esc(rater)}: all {total} clips are rated.</p>'
                '<form method="post" action="/logout"><button id="logout">Log out</button></form>',
                status,
            )
        clip = site.clips[clip_id]
        fields = "".join(
            f'<label for="{a}">{a} <small>({_esc(AXIS_HELP[a])})</small></label>'
            f'<input type="number" id="{a}" name="{a}" min="{SCORE_RANGE[0]:g}" max="{SCORE_RANGE[1]:g}" step="any" required>'
            for a in AXES
        )
        return page(
            f"""{notice}<p>Rater <b id="rater">{_esc(rater)}</b> · clip <span id="position">{done + 1}</span> of <span id="total">{total}</span></p>
<p class="brief">{_esc(clip["brief"])}</p>
<audio controls preload="auto" src="/audio/{_esc(clip_id)}"></audio>
<form method="post" action="/rate" id="rating"><input type="hidden" name="clip_id" value="{_esc(clip_id)}">
{fields}<p><button type="submit" id="submit">Save and continue</button></p></form>""",
            status,
        )

    @app.get("/rate")
    def rate():
        rater = session.get("rater")
        if rater not in site.order:
            return redirect(url_for("index"))
        return rating_form(rater)

    @app.post("/rate")
    def submit():
        rater = session.get("rater")
        if rater not in site.order:
            return login_form("log in first", 403)
        clip_id = request.form.get("clip_id", "")
        try:
            site.submit(rater, clip_id, {a: request.form.get(a, "") for a in AXES})
        except RatingImportError as exc:
            return rating_form(rater, f"not saved: {exc}", status=400)
        return rating_form(rater, saved="saved")

    @app.get("/audio/<clip_id>")
    def audio(clip_id: str):
        path = site.audio_path(session.get("rater", ""), clip_id)
        if path is None:
            abort(404)
        return send_file(path, conditional=True)

    @app.get("/api/progress")
    def progress():
        rater = session.get("rater")
        if rater not in site.order:
            return jsonify({"error": "log in first"}), 403
        clip_id, done, total = site.next_clip(rater)
        return jsonify({"rater": rater, "done": done, "total": total, "next_clip": clip_id})

    return app


def make_server(study: Path | str, host: str = "127.0.0.1", port: int = 8766):
    """A threaded WSGI server of the page (call `serve_forever`; port 0 picks a free one)."""
    from werkzeug.serving import make_server as werkzeug_server

    return werkzeug_server(host, port, create_app(study), threaded=True)
