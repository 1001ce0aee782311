"""Build the report document (sections of text, tables and figures) and render it as Markdown
and as one self-contained HTML file (figures embedded as base64 PNG, no external assets)."""

from __future__ import annotations

import base64
import html
import statistics
from dataclasses import dataclass, field
from pathlib import Path

from evaluation.reporting import figures
from evaluation.reporting.claims import claims_table
from evaluation.reporting.collect import RunData
from evaluation.reporting.tables import (
    LABEL_OF,
    NOT_RUN,
    PLANNER_LABELS,
    ablation_table,
    cocreation_table,
    error_table,
    generalisation_table,
    gmp_differences,
    label_counts,
    perception_rows,
    scaling_table,
    striking_table,
    training_table,
)

PROXY_NOTE = (
    "**All co-creation scores are from computational raters (proxy)**, not human experts: 10 seeded computational listeners "
    "that transcribe each clip and score it from documented features (`cocreation/listeners.py`). "
    "They are a stand-in for the paper's 10 professional chime players; human ratings imported with "
    "`copolicy ratings import` enter the same tables."
)


@dataclass
class Table:
    """A report table: header and rows of formatted cells."""

    header: list[str]
    rows: list[list[str]]


@dataclass
class Section:
    """A report section: title, paragraphs, an optional table and captioned figures."""

    title: str
    text: list[str] = field(default_factory=list)
    table: Table | None = None
    figures: list[tuple[str, Path]] = field(default_factory=list)  # (caption, png)


def _ci(cell: dict | None, digits: int = 2, signed: bool = False) -> str:
    """ "value\n[low, high]": the CI on a second, smaller line (see `to_markdown`, `to_html`)."""
    if cell is None:
        return "–"
    f = f"+.{digits}f" if signed else f".{digits}f"
    return f"{cell['mean']:{f}}\n[{cell['ci95'][0]:{f}}, {cell['ci95'][1]:{f}}]"


def _score(cell: dict | None) -> str:
    if cell is None:
        return "–"
    return f"{cell['mean']:.1f}\n[{cell['ci_low']:.1f}, {cell['ci_high']:.1f}] (n={cell['n_ratings']})"


def _seeds(seeds: tuple[int, ...]) -> str:
    return "{" + ", ".join(str(s) for s in seeds) + "}" if seeds else "– (deterministic)"


def _per_seed(metrics: dict, key: str = "acc_a") -> str:
    values = [p[key] for p in metrics.get("per_seed", []) if p["seed"] is not None]
    return " / ".join(f"{v:.2f}" for v in values) if len(values) > 1 else "–"


def _delta(d: dict | None) -> str:
    if d is None:
        return "–"
    poi = d["p_improvement"]
    return f"{_ci(d, 3, signed=True)} · P(GMP>) {poi['mean']:.2f}"


def _ablation_scenes(data: RunData) -> int:
    return max((len(r.trials) for r in data.evals if r.suite == "ablation"), default=0)


STATS_NOTE = (
    "Cells: mean, with its 95 % CI on the second line. Striking, ablation and generalisation CIs come from a two-level bootstrap "
    "that resamples training seeds and, independently, scenes (`evaluation/seed_stats.py`), so they include the spread between training "
    "runs; a row trained with one seed says so (its CI covers scenes only). Differences are paired on scenes, each method's seeds "
    "resampled on their own; P(GMP>) is the probability that a random training run of GMP scores above a random run of the other "
    "method on a random scene (ties count one half)."
)


def claims_section(data: RunData, n_boot: int) -> Section:
    """The claims table as the report's first section."""
    rows = claims_table(data, n_boot)
    table = Table(
        ["Claim of the paper", "paper", "this pipeline", "95% CI", "n", "P(improvement)", "verdict", "what would resolve it / note"],
        [
            [
                c.claim,
                c.paper,
                c.measured,
                f"[{c.ci95[0]:+.3f}, {c.ci95[1]:+.3f}]" if c.ci95 else "–",
                c.n,
                c.p_improvement,
                f"**{c.verdict}**",
                "; ".join(x for x in (c.resolves_at, c.note) if x) or "–",
            ]
            for c in rows
        ],
    )
    return Section(
        "Claims of the paper",
        [
            "One row per claim. Verdict: **reproduces** when the 95 % CI lies on the claimed side of zero, **does not reproduce** when it lies on the "
            "other side, **unresolved at this n** otherwise, with the seeds and scenes a gap of the measured size would need (a power estimate "
            "from the measured seed and scene variances: 95 % CI excluding zero with 80 % power). Striking claims use suite `default`, ablation "
            "claims suite `ablation`. Co-creation claims rest on the computational raters (proxy) unless the row names human raters.",
            STATS_NOTE,
        ],
        table,
    )


def striking_section(data: RunData, figure_dir: Path, n_boot: int) -> tuple[Section, list]:
    """The striking table on the default suite (CIs over seeds and scenes, ΔAcc against GMP, Freq) and the
    latency figure; also returns its rows."""
    strike = striking_table(data, "default", n_boot)
    deltas = gmp_differences(data, "default", n_boot)
    rows = []
    for r in strike:
        if r.metrics is None:
            rows.append([r.label, "–", "–", "–", "–", "–", "–", "–", "–", r.note])
            continue
        m = r.metrics
        note = "" if m["seed_variance"] or r.row == "expert" else "one training seed: CI covers scenes only"
        rows.append(
            [
                r.label,
                _ci(m["acc_a"]),
                _per_seed(m),
                _ci(m["acc_t"]),
                _ci(m["acc"], 3),
                _delta(deltas.get(r.row)),
                f"{r.freq_hz:.1f}",
                f"{m['n_scenes']} × {m['n_seeds']}",
                _seeds(r.seeds),
                note,
            ]
        )
    section = Section(
        "Evaluation of chime striking (suite `default`)",
        [
            "Closed loop in simulation on held-out scenes (suite seed 1001; training scenes use collect seed 0). Acc_a: target struck first, "
            "impulse in the audible band, nothing else touched, not muted. Acc_t: the paper's tuning accuracy from the note recogniser on the "
            "synthesised audio. Acc: Acc_a × Acc_t, the product of means as in the paper. Freq = 1 / median post-command latency "
            "(eager PyTorch for every policy, batch 1, warm, 1 torch thread, one process, pooled over seeds; a strike policy's call includes "
            "rendering the strike with the arm's IK). Every learned row predicts the same 8-dim task-space strike from the same inputs, with the "
            "same auxiliary pose read-out, perception set and training budget (docs: the comparison's terms); the dense-joint Diffusion Policy is a "
            "representation ablation, not a baseline.",
            STATS_NOTE,
        ],
        Table(
            ["Method", "Acc_a", "Acc_a per seed", "Acc_t", "Acc", "GMP − method ΔAcc", "Freq (Hz)", "scenes × seeds", "seeds", "note"], rows
        ),
        [
            (
                "Acc_a per training seed (dots) and the two-level 95 % CI (bar): look at how far the seeds of one method spread compared with the gap between methods",
                figures.per_seed_striking(strike, figure_dir / "per_seed_striking.png"),
            ),
            (
                "Post-command latency per policy (log scale, same runtime for all): GMP's bar should be the shortest; each label gives the slower policy's multiple",
                figures.latency_bars(strike, figure_dir / "latency.png"),
            ),
            (
                "Realised strike modes and success by mode (suite default, pooled seeds): several modes in use means the policy keeps the demonstrations' alternatives",
                figures.success_by_mode(strike, figure_dir / "success_by_mode.png"),
            ),
        ],
    )
    gmp = next((r for r in strike if r.row == "gmp" and r.freq_hz), None)
    for row, sampling in (("diffusion", "DDPM-100"), ("diffusion_ddim10", "DDIM-10"), ("act", "one ACT call")):
        other = next((r for r in strike if r.row == row and r.freq_hz), None)
        if gmp and other:
            section.text.append(
                f"GMP responds {gmp.freq_hz / other.freq_hz:.1f}× faster than {LABEL_OF[row]} "
                f"({gmp.freq_hz:.1f} vs {other.freq_hz:.1f} Hz; {sampling}; both eager PyTorch at 1 thread)."
            )
    return section, strike


def _hearing_table(rows: list[dict], labels: dict) -> Table:
    contexts = rows[0]["contexts"] if rows else []  # the musical contexts, in the order the study wrote them
    return Table(
        ["Performer", "clean clips", "heard", *contexts, "heard, nobody struck"],
        [
            [
                labels.get(h["performer"], h["performer"]),
                str(h["clips"]),
                f"{h['recall']:.2f} ({h['heard']}/{h['struck']})" if h["recall"] is not None else "—",
                *(f"{h[x][0]}/{h[x][1]}" for x in contexts),
                str(h["heard_not_struck"]) if "heard_not_struck" in h else "—",
            ]
            for h in rows
        ],
    )


def hearing_sections(c: dict, labels: dict) -> list[Section]:
    """What the panel's recogniser (ringing subtraction) and the energy-gain recogniser hear of the
    clean performances, and of the study's plans performed with every strike known (E-049, E-053, E-060)."""
    known = {k["summary_key"]: k for k in c.get("hearing_known", [])}
    out = []
    for key, title in (
        ("hearing_strikes", "Listener validity: what the panel hears of a clean performance (ringing subtraction)"),
        ("hearing", "Listener validity: what the energy-gain recogniser (E-049) hears of the same clips"),
    ):
        if not c.get(key):
            continue
        rows = c[key] + ([known[key]] if key in known else [])
        named = f"Recogniser: {known[key]['hearing']}. " if key in known else ""
        out.append(
            Section(
                title,
                [
                    f"{named}The notes a performer struck in its clean clips, and the share heard as the robot's, by "
                    "context: *unison* (the human plays the same note within 0.15 s), *collision* (another human note within 0.12 s), "
                    "*re-strike* (the tube sounded < 1 s before, still ringing) and *free* (`cocreation/hearing.py`); *heard, "
                    "nobody struck*: heard robot notes that no contact of the performance and no human note sounded. A context heard "
                    "more for one performer is a rating difference the plan does not explain (E-049). The *known strikes* row is the "
                    "study's own plans performed by construction, every strike known (`cocreation/hearing_bench.py`); "
                    "targets: free and re-strike ≥ 0.95, overall ≥ 0.90, heard-nobody-struck ≤ 1 % of the notes struck (E-053)."
                ],
                _hearing_table(rows, labels),
            )
        )
    return out


def _cocreation_scores_section(data: RunData, co_rows: list[dict], labels: dict, figure_dir: Path) -> Section:
    """The policy x planner table of proxy scores (the paper's co-creation table) with its three figures."""
    c = data.cocreate
    table = Table(
        ["Policy", "Planner", "Int.", "Nov.", "Coh.", "Semantic AVG", "Comp.", "Nov.", "Coh.", "Concerto AVG"],
        [
            [
                labels.get(r["policy"], r["policy"]),
                PLANNER_LABELS.get(r["planner"], r["planner"]),
                *[_score(c) for c in r["semantic"]],
                *[_score(c) for c in r["concerto"]],
            ]
            for r in co_rows
        ],
    )
    for key in ("pi0.5", "gr00t"):
        table.rows.append([key.replace("pi0.5", "π0.5").replace("gr00t", "GR00T"), "both", NOT_RUN[key], "", "", "", "", "", "", ""])
    return Section(
        "Co-creation performance — computational raters (proxy)",
        [
            PROXY_NOTE,
            f"Sessions: {', '.join(c['sessions'])}; policy checkpoints of training seed {{{c['checkpoint_seed']}}}; panel seed {c['panel_seed']}; "
            f"{c['raters']} raters, every rater rates every clip, blinded and randomised, no rating discarded. Cells: mean [bootstrap 95% CI] (n ratings). "
            f"Rating sources in the tables: {', '.join(c['sources'])}. Krippendorff's alpha per axis: "
            + ", ".join(f"{k} {v:.2f}" for k, v in sorted(c["agreement_alpha"].items()))
            + ".",
            "Planners: `anchored` retrieves semantic anchors before planning (the paper's F-Qwen role); `unanchored` maps the instruction "
            "to a style by embedding similarity alone (the off-the-shelf Qwen-vl role). Neither is a Qwen model here: the VLM path "
            "(`copolicy plan --planner transformers|openai`) needs weights that are not available offline.",
        ],
        table,
        [
            (
                "Policy × planner AVG scores — computational raters (proxy): look for the row of the anchored planner to be the warmer one",
                figures.cocreation_heatmaps(co_rows, labels, figure_dir / "cocreation_heatmaps.png"),
            ),
            (
                "Planner-side gain (anchored − unanchored) — computational raters (proxy): bars above zero mean anchoring helped that policy",
                figures.planner_gain(co_rows, labels, figure_dir / "planner_gain.png"),
            ),
            (
                "Per-axis radar, anchored planner — computational raters (proxy): a policy that strikes cleanly should sit near the scripted expert",
                figures.axis_radar(co_rows, labels, figure_dir / "axis_radar.png"),
            ),
        ],
    )


def _validity_sections(c: dict) -> list[Section]:
    """The validity controls' scores and the panel's checks (none when the study rendered no controls)."""
    sections: list[Section] = []
    validity = c.get("validity") or {}
    if validity.get("cells"):
        cell = {(v["control"], v["group"]): v for v in validity["cells"]}
        controls = list(dict.fromkeys(v["control"] for v in validity["cells"]))
        failed = [k for k in validity["checks"] if not k["passed"]]
        sections.append(
            Section(
                "Listener validity: reference performances of known quality — computational raters (proxy)",
                [
                    PROXY_NOTE,
                    "Each control (`cocreation/controls.py`) is rendered for every planned session through the same synthesis and rated blind "
                    "in the same study"
                    + (
                        f", and for every session of the calibration set(s) {', '.join(c['validity_sessions'])} (a second blinded study rated by "
                        "the same panel; no policy performs those)"
                        if c.get("validity_sessions")
                        else ""
                    )
                    + ". Cells pool planners and sessions: mean [bootstrap 95% CI] (n ratings); answer = intent (semantic) and "
                    "complementarity (concerto). Required: planned_clean > off_beat > {flail, monotone, wrong_key} > silence on answer and "
                    "coherence with non-overlapping CIs, echo lowest on novelty, silence ≤ 5, flail ≤ 30, monotone ≤ 35.",
                    f"Checks passed: {len(validity['checks']) - len(failed)} of {len(validity['checks'])}."
                    + ("" if not failed else " Failing: " + "; ".join(f"{k['name']} ({k['detail']})" for k in failed) + "."),
                ],
                Table(
                    ["Control", "Answer", "Novelty", "Coherence"],
                    [[c, *[_score(cell.get((c, g))) for g in ("answer", "novelty", "coherence")]] for c in controls],
                ),
            )
        )
        sections.append(
            Section(
                "Listener validity: the checks",
                ["Each check of the panel, with what it compared."],
                Table(
                    ["check", "passed", "detail"],
                    [[k["name"], "yes" if k["passed"] else "**no**", k["detail"]] for k in validity["checks"]],
                ),
            )
        )
    return sections


def _consistency_sections(c: dict, labels: dict) -> list[Section]:
    """The expert-consistency check per policy (none when the study did not run it)."""
    sections: list[Section] = []
    if c.get("consistency"):
        sections.append(
            Section(
                "Listener validity: no policy above the scripted expert on the same clean plans — computational raters (proxy)",
                [
                    "A policy that performs a plan cannot deserve more than the scripted expert performing the same plan, when both struck every "
                    "note cleanly. Cells: mean of (policy − expert) clip scores over those plans (all axes, all raters) with a bootstrap 95% CI; "
                    "the check passes when the CI's lower bound is ≤ 0 (`cocreation/claims.py`)."
                ],
                Table(
                    ["Policy", "policy − expert", "plans both clean", "passed"],
                    [
                        [
                            labels.get(k["policy"], k["policy"]),
                            _ci(k, 1, signed=True),
                            str(k["n_pairs"]),
                            "yes" if k["passed"] else "**no**",
                        ]
                        for k in c["consistency"]
                    ],
                ),
            )
        )
    return sections


def _clean_strikes_section(c: dict, labels: dict) -> Section:
    """Per policy x planner, the response notes struck cleanly out of those planned."""
    exec_rows: dict = {}
    for e in (e for e in c["executions"] if not e["policy"].startswith("control:")):
        a, b = exec_rows.get((e["policy"], e["planner"]), (0, 0))
        exec_rows[(e["policy"], e["planner"])] = (a + e["struck_ok"], b + e["notes"])
    return Section(
        "Co-creation: notes struck cleanly",
        ["Per policy × planner, the response notes whose strike met every Acc_a criterion (what reached the listeners)."],
        Table(
            ["Policy", "Planner", "clean strikes / planned notes"],
            [
                [labels.get(p, p), PLANNER_LABELS.get(q, q), f"{a} / {b} ({100 * a / max(b, 1):.0f}%)"]
                for (p, q), (a, b) in exec_rows.items()
            ],
        ),
    )


def cocreation_sections(data: RunData, figure_dir: Path) -> list[Section]:
    """The report's co-creation sections: scores, listener validity, expert consistency, hearing, clean strikes."""
    co_rows = cocreation_table(data)
    if not co_rows:
        return []
    labels, c = data.cocreate.get("policy_labels", {}), data.cocreate
    return [
        _cocreation_scores_section(data, co_rows, labels, figure_dir),
        *_validity_sections(c),
        *_consistency_sections(c, labels),
        *hearing_sections(c, labels),
        _clean_strikes_section(c, labels),
    ]


def error_sections(data: RunData, figure_dir: Path, n_boot: int) -> list[Section]:
    """The error-label breakdown of suite `default` (empty when no row was evaluated there)."""
    errors = error_table(data, "default", n_boot)
    if not errors:
        return []
    return [
        Section(
            "Error labels (suite `default`)",
            [
                "From simulator ground truth (`evaluation/errors.py`): E_sem — the plan's symbols not realised (wrong arm, a non-adjacent tube, "
                "no approach); E_vis — plan followed but mislocalised (adjacent tube, or a near miss); E_exec — target struck first but the strike failed."
            ],
            Table(["Method", "n", "breakdown"], [[name, str(n), label_counts({"labels": counts, "n": n})] for name, counts, n in errors]),
            [
                (
                    "Error-label shares: a policy that mostly misses by E_vis sees the plan but mislocates the tube",
                    figures.error_breakdown(errors, figure_dir / "error_labels.png"),
                )
            ],
        )
    ]


def ablation_sections(data: RunData, n_boot: int) -> list[Section]:
    """The paper's ablation table (empty when no variant was run)."""
    abl = ablation_table(data, n_boot)
    if all(r is None for _, r, _ in abl):
        return []
    mark = {True: "✓", False: "–"}
    return [
        Section(
            "Ablation study of GMP modules (suite `ablation`)",
            [
                f"Randomly positioned racks (suite seed 2002; {_ablation_scenes(data)} scenes), no occlusion or vibration. ΔAcc = Acc(full GMP) − Acc(variant) "
                'on the same scenes, seeds resampled on each side; a variant not in the profile\'s train matrix reads "not run".',
                STATS_NOTE,
            ],
            Table(
                [
                    "ST",
                    "DN",
                    "GSA",
                    "GMP head",
                    "strike action",
                    "Acc_a",
                    "Acc_a per seed",
                    "Acc_t",
                    "Acc",
                    "ΔAcc · P(GMP>)",
                    "scenes × seeds",
                    "seeds",
                ],
                [
                    [
                        *(mark[f] for f in flags),
                        *(
                            (
                                _ci(r.metrics["acc_a"]),
                                _per_seed(r.metrics),
                                _ci(r.metrics["acc_t"]),
                                _ci(r.metrics["acc"], 3),
                                _delta(delta),
                                f"{r.metrics['n_scenes']} × {r.metrics['n_seeds']}",
                                _seeds(r.seeds),
                            )
                            if r is not None
                            else ("not run",) * 7
                        ),
                    ]
                    for flags, r, delta in abl
                ],
            ),
        )
    ]


def generalisation_sections(data: RunData, n_boot: int) -> list[Section]:
    """Acc_a per distribution shift and row (empty when suite `generalisation` was not run)."""
    groups, gen = generalisation_table(data, n_boot)
    if not gen:
        return []
    return [
        Section(
            "Generalisation (suite `generalisation`; substitute for the paper's ManiSkill2 check)",
            [
                "Shifts never seen in training: two held-out rack layouts (the 5-tube pentatonic rack C D E G A at 6.5 cm, and a 6-tube rack "
                "at 8.5 cm, wider than any `world.layouts` draw), light ×0.45, a 3 cm camera shift with a re-aim, and 4 visual-only distractor "
                "objects. Whether the training data had varied layouts is `world.layouts.enabled` in the params of the run. "
                "Cells: Acc_a with its two-level 95 % CI; n = scenes × seeds."
            ],
            Table(
                ["Method", *groups, "seeds"],
                [
                    [label, *(f"{_ci(m[g]['acc_a'])} (n={m[g]['n']})" if g in m else "–" for g in groups), _seeds(seeds)]
                    for label, m, seeds in gen
                ],
            ),
        )
    ]


def perception_sections(data: RunData) -> list[Section]:
    """One perception diagnostic per probed checkpoint."""
    sections = []
    for name, result in data.perception.items():
        cv = result["probe"]["cv_error_mm_by_slot"]
        sections.append(
            Section(
                f"Perception diagnostic: did {name} see the target tube? (suite `generalisation`, training seed {result['seed']})",
                [
                    "On each trial's pre-action frame (the frame the one-call policy acts on): does the predicted strike aim at the target "
                    "tube (the tube nearest its touch point), and does a linear probe on the frozen image feature find the target tube's "
                    f"position? The probe is fitted on {result['probe']['fit_scenes']} frames of training-family layouts drawn on a stream of "
                    f"its own (cross-validated error there: median {statistics.median(cv.values()):.1f} mm over tube slots), never on a "
                    "suite's scenes. A miss is *saw it, missed* when the probe finds the target, *not seen* when it does not "
                    "(`evaluation/perception_probe.py`). One seed: counts, not CIs."
                ],
                Table(*perception_rows(result)),
            )
        )
    return sections


def scaling_sections(data: RunData, figure_dir: Path, n_boot: int) -> list[Section]:
    """The data-scaling table and curve (empty without data-scaling runs)."""
    scaling = scaling_table(data, n_boot)
    if not scaling:
        return []
    first = scaling[0]
    shares = " / ".join(str(p) for p in sorted({r["percent"] for r in scaling} - {100}))
    return [
        Section(
            f"Data scaling (suite `{first['suite']}`, training seed {first['seed']})",
            [
                f"Each policy retrained with the same seed, steps and perception set on the first {shares} % of the training split's demonstrations "
                "(nested subsets, `copolicy train --train-percent`); the 100 % point is the training-matrix run of that seed (the striking table pools all its seeds). "
                "One training seed a point: the CIs cover scenes only."
            ],
            Table(
                ["Method", "demonstrations", "share", "Acc_a", "Acc", "n trials", "seed"],
                [
                    [
                        r["label"],
                        str(r["demos"]),
                        f"{r['percent']} %",
                        _ci(r["metrics"]["acc_a"]),
                        _ci(r["metrics"]["acc"], 3),
                        str(r["metrics"]["n"]),
                        str(r["seed"]),
                    ]
                    for r in scaling
                ],
            ),
            [
                (
                    "Data scaling (95 % CI over scenes): a steeper line gains more from more demonstrations",
                    figures.data_scaling(scaling, figure_dir / "data_scaling.png"),
                )
            ],
        )
    ]


def ladder_sections(data: RunData, figure_dir: Path) -> list[Section]:
    """The learnability ladder (empty when it was not run)."""
    if data.ladder is None:
        return []
    lad, c = data.ladder, data.ladder["consistency"]
    privileged = (
        "of the privileged learner (GMP's head and training on the recorded rack pose instead of the frame: a "
        "reference that reads the scene, not a policy) "
        if any(r["kind"] == "privileged" for r in lad["rungs"])
        else ""
    )
    return [
        Section(
            f"Learnability ladder (suite `{lad['suite']}`, seed {lad['suite_seed']}: selection data, not an evaluation suite)",
            [
                f"Closed-loop Acc_a [95% CI] of the scripted expert under known errors (a mis-located rack, constant joint offsets, blind = planning "
                f"for the nominal rack pose), {privileged}and of each policy, on the same {lad['trials']} trials. "
                f"Demonstration consistency: the operator's joint waypoints for the same tube, arm and mode in scenes {c['near_shift_m'] * 1000:g} mm "
                f"apart differ by a median {c['median_rad']:.4f} rad (p90 {c['p90_rad']:.4f}; n = {c['n']}; strike_jitter {c['strike_jitter']})."
            ],
            Table(
                ["Rung", "kind", "Acc_a", "n", "main failures"],
                [
                    [
                        r["rung"],
                        r["kind"],
                        _ci(r["acc_a"]),
                        str(r["n"]),
                        ", ".join(f"{k} {v}" for k, v in sorted(r.get("reasons", {}).items(), key=lambda kv: -kv[1]) if k != "ok") or "—",
                    ]
                    for r in lad["rungs"]
                ],
            ),
            [
                (
                    "Learnability ladder (Acc_a, 95% CI): a policy's bar between two expert rungs says how precise it already is",
                    figures.ladder_bars(lad["rungs"], figure_dir / "ladder.png"),
                )
            ],
        )
    ]


def training_sections(data: RunData, figure_dir: Path, profile: str) -> list[Section]:
    """Training cost and loss curves per policy (empty without training runs)."""
    train = training_table(data)
    if not train:
        return []
    return [
        Section(
            f"Training ({profile} profile)",
            [
                "Same demonstrations, conditioning, perception set, auxiliary read-out and step budget for every policy of the comparison; each "
                "learns the task-space strike (`action.strike`), except the representation ablations (`gmp_joints`, `diffusion_joints`: the H = 32 "
                "joint segment). Wall time per run on the machine that ran it, at `train.threads` threads (– where a run kept no `--timing` file). Validation losses are each policy's own objective and "
                "are not comparable across policy families."
            ],
            Table(
                ["Policy", "stages", "parameters", "steps × batch", "wall s / run", "samples/s", "final val loss (mean ± sd)", "seeds"],
                [
                    [
                        t["policy"],
                        "+".join(t["stages"]),
                        f"{t['parameters']:,}",
                        f"{t['steps']} × {t['batch_size']}",
                        "–" if t["wall_s"] is None else f"{t['wall_s']:.0f}",
                        "–" if t["samples_per_s"] is None else f"{t['samples_per_s']:.1f}",
                        f"{t['val_loss_mean']:.3f} ± {t['val_loss_sd']:.3f}" if t["val_loss_mean"] is not None else "n/a (no val split)",
                        _seeds(tuple(t["seeds"])),
                    ]
                    for t in train
                ],
            ),
            [
                (
                    "Loss curves (validation; training loss where there is no val split), mean over seeds: flat tails mean the budget was enough",
                    figures.training_curves(data.curves, figure_dir / "training_curves.png"),
                )
            ],
        )
    ]


def build(data: RunData, figure_dir: Path, n_boot: int, profile: str = "default") -> list[Section]:
    """The report's sections: the claims table first, then the tables it draws on (striking,
    ablation, co-creation and its validity, generalisation), then the diagnostics (perception,
    error labels, data scaling, the ladder) and training."""
    striking, _ = striking_section(data, figure_dir, n_boot)
    return [
        claims_section(data, n_boot),
        striking,
        *ablation_sections(data, n_boot),
        *cocreation_sections(data, figure_dir),
        *generalisation_sections(data, n_boot),
        *perception_sections(data),
        *error_sections(data, figure_dir, n_boot),
        *scaling_sections(data, figure_dir, n_boot),
        *ladder_sections(data, figure_dir),
        *training_sections(data, figure_dir, profile),
    ]


def _md_cell(cell: str) -> str:
    """A table cell: "|" escaped, a second line (after "\n") smaller, below the first."""
    first, _, rest = cell.replace("|", "/").partition("\n")
    return f"{first}<br><sub>{rest}</sub>" if rest else first


def _bold(escaped: str) -> str:
    while escaped.count("**") >= 2:
        escaped = escaped.replace("**", "<strong>", 1).replace("**", "</strong>", 1)
    return escaped


def _html_cell(cell: str) -> str:
    first, _, rest = cell.partition("\n")
    return f"{_bold(html.escape(first))}<br><small>{html.escape(rest)}</small>" if rest else _bold(html.escape(first))


def to_markdown(sections: list[Section], title: str, preamble: list[str], figure_prefix: str = "figures") -> str:
    """The report as Markdown, figures linked under `figure_prefix`."""
    out = [f"# {title}", "", *[p + "\n" for p in preamble]]
    for s in sections:
        out += [f"## {s.title}", ""]
        out += [p + "\n" for p in s.text]
        if s.table is not None:
            out.append("| " + " | ".join(s.table.header) + " |")
            out.append("|" + "|".join("---" for _ in s.table.header) + "|")
            out += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in s.table.rows]
            out.append("")
        for caption, png in s.figures:
            out += [f"![{caption}]({figure_prefix}/{png.name})", f"*{caption}*", ""]
    return "\n".join(out) + "\n"


def to_html(sections: list[Section], title: str, preamble: list[str]) -> str:
    """The report as one HTML page, figures embedded."""

    def para(text: str) -> str:
        escaped = _bold(html.escape(text))
        while "`" in escaped:
            escaped = escaped.replace("`", "<code>", 1).replace("`", "</code>", 1)
        return f"<p>{escaped}</p>"

    body = [f"<h1>{html.escape(title)}</h1>", *[para(p) for p in preamble]]
    for s in sections:
        body.append(f"<h2>{html.escape(s.title)}</h2>")
        body += [para(p) for p in s.text]
        if s.table is not None:
            body.append("<table><thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in s.table.header) + "</tr></thead><tbody>")
            body += ["<tr>" + "".join(f"<td>{_html_cell(c)}</td>" for c in row) + "</tr>" for row in s.table.rows]
            body.append("</tbody></table>")
        for caption, png in s.figures:
            data = base64.b64encode(png.read_bytes()).decode("ascii")
            body.append(
                f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}"/><figcaption>{html.escape(caption)}</figcaption></figure>'
            )
    style = (
        "body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}"
        "table{border-collapse:collapse;font-size:13px;margin:1em 0}th,td{border:1px solid #ccc;padding:3px 7px;text-align:left}"
        "th{background:#eee}img{max-width:100%}figcaption{font-style:italic;font-size:13px}code{background:#f3f3f3;padding:0 3px}"
    )
    return (
        f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title><style>{style}</style></head><body>\n'
        + "\n".join(body)
        + "\n</body></html>\n"
    )
