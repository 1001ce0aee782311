"""The rating page for human experts (`copolicy ratings serve`), built the way listening tests
are (ITU-R BS.1534 / MUSHRA pages): a rater opens their personal link, hears their blinded clips
in their assigned order, plays each to its end, and scores the clip's own axes on 0–100 sliders
with labelled ranges.

- **Who rates:** each rater has a secret link token (`create_study` draws it; `copolicy ratings
  links` prints the links). The link opens a server-side session kept in the study's
  `private/sessions.json`, so sessions survive a restart and end at logout, after
  `SESSION_LIFETIME_S`, or when the rater opens their link `SESSIONS_PER_RATER` more times (the
  file stays small however often a link is opened; a rater whose session ended opens their link
  again and goes on where they were). The cookie is HttpOnly and SameSite=Strict, and every form
  carries the session's CSRF token. A damaged `sessions.json` stops the server at start-up, and
  answers 503 naming the file while it runs.
- **What they see:** only the rater-facing tables (`blind/`, `ratings.parquet`); the condition
  key (`key/`) is never opened. Audio goes out without validators (no ETag, no Last-Modified,
  no caching), and only the rater's current clip is served.
- **What is kept:** a submission is accepted only for the rater's next clip in their assigned
  order, only on that clip's design axes, and only once the clip has been played to its end
  (the page enables the button on the audio's `ended` event; the server checks that every byte
  of the clip's audio was sent to this session — byte ranges counted as they go out, so a HEAD
  or an aborted download counts for nothing — and that the clip's duration has passed since the
  first of them went out). It goes through `study.append_ratings` (the
  validation of `copolicy ratings import`) under the study's cross-process lock, so no
  acknowledged rating is lost and none is stored twice.
"""

from __future__ import annotations

import datetime as dt
import hmac
import json
import secrets
import sys
import time
from pathlib import Path

from cocreation.ratings.schemas import SCORE_RANGE
from cocreation.ratings.study import (
    ASSIGNMENTS_FILE,
    CLIPS_FILE,
    RATINGS_FILE,
    RatingImportError,
    StudyFileError,
    append_ratings,
    rater_tokens,
    read_table,
    remove_study_partials,
    study_lock,
)
from infra.atomic import atomic_open

SESSIONS_FILE = "private/sessions.json"
COOKIE = "copolicy_rater_session"
PLAYBACK_SLACK_S = 0.25  # a submission may come this much before the clip's duration has passed since it was served
SESSION_LIFETIME_S = 12 * 3600.0  # a session ends this long after the link opened it
SESSIONS_PER_RATER = 4  # opening a link again ends that rater's oldest session beyond this many
AUDIO_CHUNK = 64 * 1024  # bytes a write of the audio response
SCALE = ((0, "bad"), (20, "poor"), (40, "fair"), (60, "good"), (80, "excellent"))  # BS.1534's labelled ranges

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
label {{ display: block; margin-top: 1rem; font-weight: 600; }} small {{ font-weight: normal; color: #555; }}
input[type=range] {{ width: 100%; }} .scale {{ display: flex; justify-content: space-between; font-size: .8rem; color: #555; }}
output {{ font-weight: 600; }} audio {{ width: 100%; margin: .8rem 0; }} .brief {{ color: #333; font-style: italic; }}
progress {{ width: 100%; }}
</style></head><body>
<h1>Listening study</h1>
{body}
</body></html>"""

SCRIPT = """<script>
const audio = document.getElementById("clip"), submit = document.getElementById("submit");
const sliders = Array.from(document.querySelectorAll("input[type=range]"));
const touched = new Set();
function update() {
  const ready = document.getElementById("played").value === "1" && touched.size === sliders.length;
  submit.disabled = !ready;
  document.getElementById("hint").textContent = ready ? "" :
    (document.getElementById("played").value !== "1" ? "Play the clip to its end to rate it." : "Move every slider.");
}
audio.addEventListener("ended", () => { document.getElementById("played").value = "1"; update(); });
for (const s of sliders) {
  s.addEventListener("input", () => { touched.add(s.name); document.getElementById(s.name + "-value").textContent = s.value; update(); });
}
update();
</script>"""


def _esc(text: str) -> str:
    return str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")


class SessionStore:
    """Rater sessions on disk (`private/sessions.json`, written atomically under the study lock and
    read under its shared lock): session id -> rater, CSRF token, creation time (s since the
    epoch) and when the rater's current clip was served."""

    def __init__(self, study: Path):
        self.study, self.path = study, study / SESSIONS_FILE

    def _read(self) -> dict:
        """Every session on file; StudyFileError naming the file when it is damaged."""
        try:
            text = self.path.read_text()
        except FileNotFoundError:
            return {}
        try:
            sessions = json.loads(text)
            if not isinstance(sessions, dict) or not all(
                isinstance(v, dict) and {"rater", "csrf", "served"} <= v.keys() for v in sessions.values()
            ):
                raise ValueError("expected {session id: {rater, csrf, created, served}}")
        except ValueError as exc:
            raise StudyFileError(f"{self.path}: damaged ({exc}); delete it to end every rater's session (no rating is lost)") from None
        return sessions

    @staticmethod
    def _live(sessions: dict, now: float) -> dict:
        return {sid: s for sid, s in sessions.items() if 0 <= now - s.get("created", -SESSION_LIFETIME_S) < SESSION_LIFETIME_S}

    def check(self) -> None:
        """StudyFileError when the sessions file is damaged (the server's start-up check)."""
        with study_lock(self.study, shared=True):
            self._read()

    def _write(self, sessions: dict) -> None:
        with atomic_open(self.path, "w") as handle:
            json.dump(sessions, handle, indent=1, sort_keys=True)
        self.path.chmod(0o600)

    def create(self, rater: str) -> str:
        """A new session for `rater`; expired sessions and the rater's oldest beyond
        `SESSIONS_PER_RATER` end."""
        sid, now = secrets.token_urlsafe(32), time.time()
        with study_lock(self.study):
            sessions = self._live(self._read(), now)
            theirs = sorted((s["created"], k) for k, s in sessions.items() if s["rater"] == rater)
            for _, old in theirs[: max(0, len(theirs) - SESSIONS_PER_RATER + 1)]:
                del sessions[old]
            sessions[sid] = {"rater": rater, "csrf": secrets.token_urlsafe(24), "created": now, "served": {}}
            self._write(sessions)
        return sid

    def get(self, sid: str | None) -> dict | None:
        """The live session `sid`, else None."""
        if not sid:
            return None
        with study_lock(self.study, shared=True):
            return self._live(self._read(), time.time()).get(sid)

    def sent(self, sid: str, clip_id: str, start: int, stop: int, first_byte_time: float) -> None:
        """Note that bytes [start, stop) of the clip's audio went out to session `sid` (merged with
        what went out before) and when its first bytes did."""
        with study_lock(self.study):
            sessions = self._read()
            if sid in sessions:
                session = sessions[sid]
                session["served"].setdefault(clip_id, first_byte_time)
                spans = sorted([*session.setdefault("sent", {}).get(clip_id, []), [start, stop]])
                merged = [spans[0]]
                for a, b in spans[1:]:
                    if a <= merged[-1][1]:
                        merged[-1][1] = max(merged[-1][1], b)
                    else:
                        merged.append([a, b])
                session["sent"][clip_id] = merged
                self._write(sessions)

    def delete(self, sid: str) -> None:
        """End session `sid` (no-op when it is unknown)."""
        with study_lock(self.study):
            sessions = self._read()
            if sessions.pop(sid, None) is not None:
                self._write(sessions)


class RatingSite:
    """The study's rater-facing state: clips, each rater's order, who rated what, the links."""

    def __init__(self, study: Path | str):
        self.study = Path(study)
        remove_study_partials(self.study)  # temp files of a writer that was killed (under the lock: no live writer is mid-write)
        clips = read_table(self.study, CLIPS_FILE).to_pylist()
        self.clips = {c["clip_id"]: c for c in clips}
        self.order: dict[str, list[str]] = {}
        for a in sorted(read_table(self.study, ASSIGNMENTS_FILE).to_pylist(), key=lambda a: (a["rater_id"], a["position"])):
            self.order.setdefault(a["rater_id"], []).append(a["clip_id"])
        read_table(self.study, RATINGS_FILE)  # the ratings table must exist before raters write to it
        self.tokens = rater_tokens(self.study)
        self.sessions = SessionStore(self.study)
        self.sessions.check()

    def rater_of_token(self, token: str) -> str | None:
        """The rater whose secret link token this is (compared in constant time), else None."""
        found = None
        for rater, secret in self.tokens.items():
            if hmac.compare_digest(secret.encode(), token.encode()):
                found = rater
        return found

    def rated(self, rater: str) -> set[str]:
        """Clips `rater` has scored on every one of the clip's axes."""
        rows = read_table(self.study, RATINGS_FILE).select(["rater_id", "clip_id", "axis"]).to_pylist()
        axes: dict[str, set[str]] = {}
        for r in rows:
            if r["rater_id"] == rater:
                axes.setdefault(r["clip_id"], set()).add(r["axis"])
        return {c for c, a in axes.items() if a >= set(self.clips[c]["axes"])}

    def next_clip(self, rater: str) -> tuple[str | None, int, int]:
        """(first unrated clip in the rater's order or None, clips done, clips assigned)."""
        done = self.rated(rater)
        order = self.order[rater]
        pending = [c for c in order if c not in done]
        return (pending[0] if pending else None), len(order) - len(pending), len(order)

    def submit(self, rater: str, session: dict, clip_id: str, form: dict[str, str]) -> int:
        """Validate and append one clip's scores (form strings) for `rater`; RatingImportError
        (nothing written) names what is wrong."""
        expected, _, _ = self.next_clip(rater)
        if clip_id != expected:
            raise RatingImportError(f"clip {clip_id!r} is not your next clip; clips are rated in your assigned order")
        clip = self.clips[clip_id]
        served = session["served"].get(clip_id)
        size = (self.study / clip["audio_path"]).stat().st_size
        whole = session.get("sent", {}).get(clip_id) == [[0, size]]
        if form.get("played") != "1" or not whole or served is None or time.time() - served < clip["duration_s"] - PLAYBACK_SLACK_S:
            raise RatingImportError("play the clip to its end before rating it")
        rows = []
        now = dt.datetime.now(dt.UTC)
        for axis in clip["axes"]:
            raw = form.get(axis, "").strip()
            try:
                score = float(raw)
            except ValueError:
                raise RatingImportError(f"{axis}: expected a number in {list(SCORE_RANGE)}, got {raw!r}") from None
            rows.append({"rater_id": rater, "clip_id": clip_id, "axis": axis, "score": score, "time": now, "source": "human"})
        return append_ratings(self.study, rows, where="submission")

    def audio_path(self, rater: str, clip_id: str, column: str = "audio_path") -> Path | None:
        """The audio of the rater's current clip (`column` "seed_audio_path": its seed phrase),
        inside the study's audio folder; else None."""
        if self.next_clip(rater)[0] != clip_id or not self.clips[clip_id].get(column):
            return None
        path = (self.study / self.clips[clip_id][column]).resolve()
        audio_root = (self.study / "audio").resolve()
        return path if path.is_file() and audio_root in path.parents else None


def _slider(axis: str) -> str:
    ticks = "".join(f"<span>{low}–{low + 20} {name}</span>" for low, name in SCALE)
    return (
        f'<label for="{axis}">{axis} <small>({_esc(AXIS_HELP[axis])})</small> <output id="{axis}-value">–</output></label>'
        f'<input type="range" id="{axis}" name="{axis}" min="{SCORE_RANGE[0]:g}" max="{SCORE_RANGE[1]:g}" step="1" value="50">'
        f'<div class="scale">{ticks}</div>'
    )


class RatingPages:
    """The page's HTML responses for one study: every one no-store and unframeable."""

    def __init__(self, site: RatingSite) -> None:
        self.site = site

    def page(self, body: str, status: int = 200):
        """`body` in the page template, with headers that forbid caching and framing."""
        from flask import make_response

        response = make_response(PAGE.format(body=body), status)
        response.headers.update({"Content-Type": "text/html; charset=utf-8", "Cache-Control": "no-store", "X-Frame-Options": "DENY"})
        return response

    def damaged(self, exc: StudyFileError):
        """503 naming the damaged file (the organiser's console gets the whole message)."""
        print(f"ratings serve: {exc}", file=sys.stderr, flush=True)
        name = _esc(Path(str(exc).split(":")[0]).name)
        return self.page(f'<p class="error" id="error">the study cannot be served right now: {name} is damaged</p>', 503)

    def welcome(self, message: str = "", status: int = 200):
        """The landing page (an error `message` above it), which asks for the rater's personal link."""
        error = f'<p class="error" id="error">{_esc(message)}</p>' if message else ""
        return self.page(f"{error}<p id='welcome'>Open the personal link your study organiser sent you.</p>", status)

    def rating_form(self, rater: str, session: dict, message: str = "", saved: str = "", status: int = 200):
        """The rater's next clip with its sliders, or the thank-you page once every clip is rated."""
        clip_id, done, total = self.site.next_clip(rater)
        notice = (f'<p class="error" id="error">{_esc(message)}</p>' if message else "") + (
            f'<p class="note" id="saved">{_esc(saved)}</p>' if saved else ""
        )
        csrf = f'<input type="hidden" name="csrf" value="{_esc(session["csrf"])}">'
        logout = f'<form method="post" action="/logout">{csrf}<button id="logout">Log out</button></form>'
        if clip_id is None:
            return self.page(f'{notice}<p id="finished">Thank you: all {total} clips are rated.</p>{logout}', status)
        clip = self.site.clips[clip_id]
        seed = (
            f'<p><label for="seed">The seed phrase (the same for every response to this session)</label></p>'
            f'<audio id="seed" controls preload="none" src="/seed/{_esc(clip_id)}"></audio>'
            if clip.get("seed_audio_path")
            else ""
        )
        return self.page(
            f"""{notice}<p>Clip <span id="position">{done + 1}</span> of <span id="total">{total}</span></p>
<progress id="progress" value="{done}" max="{total}"></progress>
<p class="brief" id="brief">{_esc(clip["brief"])}</p>{seed}
<p><label for="clip">The response to rate</label></p>
<audio id="clip" controls preload="auto" src="/audio/{_esc(clip_id)}"></audio>
<form method="post" action="/rate" id="rating">{csrf}<input type="hidden" name="clip_id" value="{_esc(clip_id)}">
<input type="hidden" name="played" id="played" value="0">
{"".join(_slider(a) for a in clip["axes"])}
<p><button type="submit" id="submit">Save and continue</button> <small id="hint"></small></p></form>{logout}{SCRIPT}""",
            status,
        )


def _current(site: RatingSite) -> tuple[str | None, dict | None, str | None]:
    """(rater, session, session id) of the request's cookie, or Nones when it opens no live session."""
    from flask import request

    sid = request.cookies.get(COOKIE)
    session = site.sessions.get(sid)
    if session is None or session["rater"] not in site.order:
        return None, None, None
    return session["rater"], session, sid


def _csrf_ok(session: dict) -> bool:
    from flask import request

    return hmac.compare_digest(session["csrf"].encode(), request.form.get("csrf", "").encode())


def _add_session_routes(app, site: RatingSite, pages: RatingPages) -> None:
    """`/` (welcome or the rating page), `/r/<token>` (a rater's link opens a session), `/logout`."""
    from flask import make_response, redirect, url_for

    @app.get("/")
    def index():
        rater, _, _ = _current(site)
        return redirect(url_for("rate")) if rater else pages.welcome()

    @app.get("/r/<token>")
    def link(token: str):
        rater = site.rater_of_token(token)
        if rater is None:
            return pages.welcome("this link is not valid for this study", 403)
        response = redirect(url_for("rate"))
        response.set_cookie(COOKIE, site.sessions.create(rater), httponly=True, samesite="Strict", path="/")
        return response

    @app.post("/logout")
    def logout():
        rater, session, sid = _current(site)
        if rater is None or not _csrf_ok(session):
            return pages.welcome("not logged in", 403)
        site.sessions.delete(sid)
        response = make_response(pages.welcome("logged out"))
        response.delete_cookie(COOKIE, path="/")
        return response


def _add_rating_routes(app, site: RatingSite, pages: RatingPages) -> None:
    """`GET /rate` (the next clip), `POST /rate` (a rating, kept only as `RatingSite.submit` allows), `/api/progress`."""
    from flask import jsonify, redirect, request, url_for

    @app.get("/rate")
    def rate():
        rater, session, _ = _current(site)
        if rater is None:
            return redirect(url_for("index"))
        return pages.rating_form(rater, session)

    @app.post("/rate")
    def submit():
        rater, session, _ = _current(site)
        if rater is None:
            return pages.welcome("open your personal link first", 403)
        if not _csrf_ok(session):
            return pages.rating_form(
                rater, session, "not saved: the form's security token is missing or stale; reload the page", status=403
            )
        try:
            site.submit(rater, session, request.form.get("clip_id", ""), dict(request.form))
        except RatingImportError as exc:
            return pages.rating_form(rater, session, f"not saved: {exc}", status=400)
        return pages.rating_form(rater, site.sessions.get(request.cookies.get(COOKIE)) or session, saved="saved")

    @app.get("/api/progress")
    def progress():
        rater, _, _ = _current(site)
        if rater is None:
            return jsonify({"error": "open your personal link first"}), 403
        clip_id, done, total = site.next_clip(rater)
        return jsonify({"done": done, "total": total, "next_clip": clip_id})


def _add_audio_routes(app, site: RatingSite) -> None:
    """`/audio/<clip_id>` (the current clip, byte ranges counted as they go out) and `/seed/<clip_id>`."""
    from flask import abort, send_file

    @app.get("/audio/<clip_id>")
    def audio(clip_id: str):
        rater, _, sid = _current(site)
        path = site.audio_path(rater, clip_id) if rater else None
        if path is None:
            abort(404)
        return _counted_audio(site, sid, clip_id, path)

    @app.get("/seed/<clip_id>")
    def seed(clip_id: str):
        rater, _, _ = _current(site)
        path = site.audio_path(rater, clip_id, "seed_audio_path") if rater else None
        if path is None:
            abort(404)
        response = send_file(path, conditional=False, etag=False, max_age=0)
        response.headers.pop("Last-Modified", None)  # no validator that could order clips
        response.headers["Cache-Control"] = "no-store"
        return response


def _counted_audio(site: RatingSite, sid: str, clip_id: str, path: Path):
    """The clip's bytes (the request's range, if any) with what went out recorded in the session
    when the response ends: a HEAD sends none, a client that stops listening counts only what it got."""
    from flask import Response, make_response, request

    size = path.stat().st_size
    start, stop, status = 0, size, 200
    if request.range is not None:
        span = request.range.range_for_length(size)
        if span is None:
            response = make_response("", 416)
            response.headers["Content-Range"] = f"bytes */{size}"
            return response
        (start, stop), status = span, 206

    def body():
        sent, first = start, None
        try:
            with open(path, "rb") as handle:
                handle.seek(start)
                while sent < stop:
                    chunk = handle.read(min(AUDIO_CHUNK, stop - sent))
                    if not chunk:
                        break
                    first = first if first is not None else time.time()
                    yield chunk
                    sent += len(chunk)
        finally:
            if sent > start:
                site.sessions.sent(sid, clip_id, start, sent, first)

    response = Response(body(), status, mimetype="audio/wav", direct_passthrough=True)
    response.headers.update({"Content-Length": str(stop - start), "Accept-Ranges": "bytes", "Cache-Control": "no-store"})
    if status == 206:
        response.headers["Content-Range"] = f"bytes {start}-{stop - 1}/{size}"
    return response


def create_app(study: Path | str):
    """The Flask app of the rating page for `study`."""
    from flask import Flask

    site = RatingSite(study)
    pages = RatingPages(site)
    app = Flask("copolicy.ratings")
    app.register_error_handler(StudyFileError, pages.damaged)
    _add_session_routes(app, site, pages)
    _add_rating_routes(app, site, pages)
    _add_audio_routes(app, site)
    return app


def rater_links(study: Path | str, base_url: str) -> dict[str, str]:
    """Rater id -> their personal link to the page served at `base_url`."""
    return {rater: f"{base_url.rstrip('/')}/r/{token}" for rater, token in sorted(rater_tokens(study).items())}


def make_server(study: Path | str, host: str = "127.0.0.1", port: int = 8766):
    """A threaded WSGI server of the page (call `serve_forever`; port 0 picks a free one)."""
    from werkzeug.serving import make_server as werkzeug_server

    from infra.serving import bound_socket

    app = create_app(study)
    sock = bound_socket(host, port)  # a bind error is a RuntimeError naming the address, not werkzeug's exit(1)
    try:
        return werkzeug_server(host, sock.getsockname()[1], app, threaded=True, fd=sock.fileno())
    finally:
        sock.close()  # werkzeug serves a duplicate of it
