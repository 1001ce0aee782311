"""Parse backends: PlanRequest -> StructuredPlan Z_t, all validated by `validate_plan`.

- anchored: anchor retrieval (cosine on MiniLM + explicit tempo/metre terms); the best match
  sets the style, and the top-M anchors of that style give tempo, metre, role and dynamics
  from their expected plans. The F-Qwen analog.
- unanchored: the same instruction parsing without the bank: style by zero-shot similarity of
  the instruction to the style *names*, and generic defaults (tempo from the words or 100 BPM,
  4/4, role call_response, dynamics mf). The Qwen-vl analog: it knows words, not the bank's plans.
- transformers: a local Qwen2-VL-family checkpoint prompted with the paper's template, the
  egocentric frame as an image input; its JSON is extracted and validated.
- openai: any OpenAI-compatible chat endpoint (e.g. vLLM serving Qwen-VL).
Model backends that return no valid plan fall back to `fallback` (default anchored) and log a
warning on the `copolicy.planner` logger; the result records the reason.
"""

from __future__ import annotations

import base64
import io
import json
import logging
import re
import time
import urllib.error
import urllib.request
from abc import ABC, abstractmethod
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from cocreation.anchors.bank import AnchorBank, parse_meter, parse_tempo
from cocreation.anchors.styles import STYLES
from cocreation.planner.prompt import SYSTEM_LINE, PlanParseError, build_prompt, extract_plan
from cocreation.planner.request import PlanRequest
from pipeline.music.pitch import note_to_midi
from pipeline.music.structured_plan import StructuredPlan, validate_plan

LOG = logging.getLogger("copolicy.planner")
MAX_LATENCY_MS = 500.0
_PC = ("C", "C#", "D", "Eb", "E", "F", "F#", "G", "Ab", "A", "Bb", "B")


@dataclass(frozen=True)
class ParseResult:
    """A planner's answer: the structured plan, the backend that made it, its prompt, the anchors it retrieved,
    why it fell back (if it did) and its latency (ms)."""

    plan: StructuredPlan
    backend: str  # the backend whose plan this is
    prompt: str
    anchor_ids: tuple[str, ...]
    fallback_reason: str | None
    latency_ms: float


class Parser(Protocol):
    """A planner backend: `parse` turns a request into a structured plan."""

    name: str

    def parse(self, request: PlanRequest) -> ParseResult:
        """The structured plan for `request`."""


def intent_from_instruction(text: str) -> str:
    """The intent an instruction states (echo, accompany, answer, ...) from its words."""
    t = text.lower()
    if re.search(r"\b(echo|repeat|copy|same as me|play it back)\b", t):
        return "echo"
    if re.search(r"\b(accompan\w*|back me|support me|play along)\b", t):
        return "accompany"
    if re.search(r"\b(continue|finish|complete)\b", t):
        return "continue"
    return "create"


def estimate_key(notes: tuple[str, ...]) -> str:
    """Major or minor key whose scale holds most of the seed, preferring a tonic on the first or
    last note and tonic-triad members."""
    pcs = [note_to_midi(n) % 12 for n in notes]
    best, best_score = "C major", -1.0
    for tonic in range(12):
        for mode, steps, third in (("major", (0, 2, 4, 5, 7, 9, 11), 4), ("minor", (0, 2, 3, 5, 7, 8, 10), 3)):
            scale = {(tonic + s) % 12 for s in steps}
            score = sum(p in scale for p in pcs) * 2.0 + 1.5 * (pcs[0] == tonic) + 2.0 * (pcs[-1] == tonic)
            score += 0.5 * sum(p in {tonic, (tonic + third) % 12, (tonic + 7) % 12} for p in pcs) - 0.01 * (mode == "minor")
            if score > best_score:
                best, best_score = f"{_PC[tonic]} {mode}", score
    return best


def _plan(request: PlanRequest, intent: str, style: str, tempo: float, meter: str, role: str, dynamics: str) -> StructuredPlan:
    if intent == "accompany":
        role = "accompaniment"
    elif intent == "echo":
        role = "echo"
    data = StructuredPlan(
        intent,
        style,
        float(tempo),
        meter,
        estimate_key(request.seed_notes),
        request.seed_notes,
        role,
        request.available_notes,
        MAX_LATENCY_MS,
        "alternate",
        dynamics,
    ).to_dict()
    return validate_plan(data)  # validated on every path


class AnchoredParser:
    """The anchored planner: retrieves the `top_m` anchors of the best-matching style and plans from them."""

    name = "anchored"

    def __init__(self, bank: AnchorBank, top_m: int = 3):
        self.bank = bank
        self.top_m = top_m

    def parse(self, request: PlanRequest) -> ParseResult:
        """The plan for `request` from the anchors it retrieves (style, tempo, dynamics, contour)."""
        start = time.perf_counter()
        ranked = self.bank.query(request.instruction, len(self.bank.rows), request.tempo_bpm)
        style = ranked[0][1]["style"]  # the best match decides the style (a vote over near-ties is fragile)
        hits = [(score, row) for score, row in ranked if row["style"] == style][: self.top_m]
        plans = [json.loads(row["expected_plan"]) for _, row in hits]
        tempo = request.tempo_bpm or parse_tempo(request.instruction) or sum(p["tempo_bpm"] for p in plans) / len(plans)
        meter = parse_meter(request.instruction) or Counter(p["meter"] for p in plans).most_common(1)[0][0]
        role = Counter(p["robot_role"] for p in plans).most_common(1)[0][0]
        dynamics = Counter(p["dynamics"] for p in plans).most_common(1)[0][0]
        plan = _plan(request, intent_from_instruction(request.instruction), style, tempo, meter, role, dynamics)
        anchors = [row for _, row in hits]
        return ParseResult(
            plan,
            self.name,
            build_prompt(request, anchors),
            tuple(r["anchor_id"] for r in anchors),
            None,
            (time.perf_counter() - start) * 1e3,
        )


class UnanchoredParser:
    """The unanchored planner: the style nearest the instruction by text embedding, no anchors."""

    name = "unanchored"

    def parse(self, request: PlanRequest) -> ParseResult:
        """The plan for `request` from the nearest style's defaults."""
        from cocreation.anchors.embedding import embed

        start = time.perf_counter()
        names = list(STYLES)
        vectors = embed([request.instruction] + names)
        style = names[int((vectors[1:] @ vectors[0]).argmax())]
        tempo = request.tempo_bpm or parse_tempo(request.instruction) or 100.0
        meter = parse_meter(request.instruction) or "4/4"
        plan = _plan(request, intent_from_instruction(request.instruction), style, tempo, meter, "call_response", "mf")
        return ParseResult(plan, self.name, build_prompt(request, None), (), None, (time.perf_counter() - start) * 1e3)


class _ModelParser(ABC):
    """Shared prompt building, JSON extraction and fallback of the model backends."""

    name = "model"

    def __init__(self, fallback: Parser, bank: AnchorBank | None = None, top_m: int = 3):
        self.fallback = fallback
        self.bank = bank
        self.top_m = top_m

    @abstractmethod
    def _complete(self, prompt: str, request: PlanRequest) -> str:
        """The model's raw text answer to `prompt`."""

    def parse(self, request: PlanRequest) -> ParseResult:
        start = time.perf_counter()
        anchors = [row for _, row in self.bank.query(request.instruction, self.top_m, request.tempo_bpm)] if self.bank else None
        prompt = build_prompt(request, anchors)
        try:
            plan = extract_plan(self._complete(prompt, request))
            return ParseResult(
                plan, self.name, prompt, tuple(r["anchor_id"] for r in anchors or []), None, (time.perf_counter() - start) * 1e3
            )
        except (PlanParseError, OSError, urllib.error.URLError, TimeoutError, KeyError, ValueError) as exc:
            reason = f"{self.name} backend gave no valid plan ({type(exc).__name__}: {str(exc)[:300]}); using {self.fallback.name}"
            LOG.warning(reason)
            result = self.fallback.parse(request)
            return ParseResult(result.plan, result.backend, prompt, result.anchor_ids, reason, (time.perf_counter() - start) * 1e3)


class TransformersParser(_ModelParser):
    """A local Qwen2-VL-family checkpoint (`model_path` with config, weights and tokenizer).
    When the checkpoint has an image processor (`preprocessor_config.json`) and the request a
    frame, the frame goes in as an image input through the checkpoint's processor, placed before
    the prompt as Qwen2-VL's chat format places it; otherwise the model reads the prompt alone."""

    name = "transformers"

    def __init__(self, model_path: Path | str, fallback: Parser, bank: AnchorBank | None = None, top_m: int = 3, max_new_tokens: int = 256):
        super().__init__(fallback, bank, top_m)
        from transformers import AutoModelForImageTextToText, AutoProcessor, AutoTokenizer

        path = Path(model_path)
        if not (path / "config.json").exists():
            raise FileNotFoundError(f"{path}: no config.json; expected a local transformers checkpoint (weights are not downloaded)")
        self.processor = (
            AutoProcessor.from_pretrained(path, local_files_only=True) if (path / "preprocessor_config.json").exists() else None
        )
        self.tokenizer = (
            self.processor.tokenizer if self.processor is not None else AutoTokenizer.from_pretrained(path, local_files_only=True)
        )
        self.model = AutoModelForImageTextToText.from_pretrained(path, local_files_only=True).eval()
        self.max_new_tokens = max_new_tokens

    def _inputs(self, prompt: str, request: PlanRequest) -> dict:
        """Token ids (and, with a frame and an image processor, pixel values and the image grid)."""
        image = None
        if request.frame_png and self.processor is not None:
            from PIL import Image

            try:
                image = Image.open(io.BytesIO(request.frame_png)).convert("RGB")
            except OSError as exc:
                raise ValueError(f"frame_png: not a readable image ({exc})") from None
        user = [{"type": "image"}, {"type": "text", "text": prompt}] if image is not None else prompt
        messages = [{"role": "system", "content": SYSTEM_LINE}, {"role": "user", "content": user}]
        template_owner = self.processor if image is not None else self.tokenizer
        if getattr(template_owner, "chat_template", None):
            text = template_owner.apply_chat_template(messages, tokenize=False, add_generation_prompt=True)
        else:
            vision = f"<|vision_start|>{self.processor.image_token}<|vision_end|>" if image is not None else ""
            text = f"{SYSTEM_LINE}\n\n{vision}{prompt}\n\nJSON:"
        if image is not None:
            return dict(self.processor(text=[text], images=[image], return_tensors="pt"))
        return dict(self.tokenizer(text, return_tensors="pt", return_token_type_ids=False))

    def _complete(self, prompt: str, request: PlanRequest) -> str:
        import torch

        inputs = self._inputs(prompt, request)
        with torch.no_grad():
            output = self.model.generate(**inputs, max_new_tokens=self.max_new_tokens, do_sample=False)
        return self.tokenizer.decode(output[0, inputs["input_ids"].shape[1] :], skip_special_tokens=True)


class OpenAIParser(_ModelParser):
    """POST {base_url}/chat/completions (OpenAI-compatible), temperature 0, the frame as a data URL."""

    name = "openai"

    def __init__(
        self,
        base_url: str,
        model: str,
        fallback: Parser,
        bank: AnchorBank | None = None,
        top_m: int = 3,
        api_key: str | None = None,
        timeout_s: float = 30.0,
    ):
        super().__init__(fallback, bank, top_m)
        self.url = base_url.rstrip("/") + "/chat/completions"
        self.model_name = model
        self.api_key = api_key
        self.timeout_s = timeout_s

    def _complete(self, prompt: str, request: PlanRequest) -> str:
        content: list[dict] = [{"type": "text", "text": prompt}]
        if request.frame_png:
            content.append(
                {"type": "image_url", "image_url": {"url": "data:image/png;base64," + base64.b64encode(request.frame_png).decode()}}
            )
        body = {
            "model": self.model_name,
            "temperature": 0,
            "messages": [{"role": "system", "content": SYSTEM_LINE}, {"role": "user", "content": content}],
        }
        headers = {"Content-Type": "application/json"}
        if self.api_key:
            headers["Authorization"] = f"Bearer {self.api_key}"
        req = urllib.request.Request(self.url, json.dumps(body).encode(), headers, method="POST")
        with urllib.request.urlopen(req, timeout=self.timeout_s) as response:
            reply = json.loads(response.read())
        return reply["choices"][0]["message"]["content"]
