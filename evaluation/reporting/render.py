"""Build the report document (sections of text, tables and figures) and render it as Markdown
and as one self-contained HTML file (figures embedded as base64 PNG, no external assets)."""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass, field
from pathlib import Path

from evaluation.reporting import figures
from evaluation.reporting.collect import RunData
from evaluation.reporting.tables import (NOT_RUN, PLANNER_LABELS, ablation_table, cocreation_table, error_table, generalisation_table,
                                         gmp_differences, label_counts, scaling_table, striking_table, training_table)

PROXY_NOTE = ("**All co-creation scores are from computational raters (proxy)**, not human experts: 10 seeded computational listeners "
              "that transcribe each clip and score it from documented features (`evaluation/cocreate/listeners.py`). "
              "They are a stand-in for the paper's 10 professional chime players; human ratings imported with "
              "`copolicy ratings import` enter the same tables.")


@dataclass
class Table:
    header: list[str]
    rows: list[list[str]]


@dataclass
class Section:
    title: str
    text: list[str] = field(default_factory=list)
    table: Table | None = None
    figures: list[tuple[str, Path]] = field(default_factory=list)  # (caption, png)


def _ci(cell: dict | None, digits: int = 2, signed: bool = False) -> str:
    if cell is None:
        return "–"
    f = f"+.{digits}f" if signed else f".{digits}f"
    return f"{cell['mean']:{f}} [{cell['ci95'][0]:{f}}, {cell['ci95'][1]:{f}}]"


def _score(cell: dict | None) -> str:
    if cell is None:
        return "–"
    return f"{cell['mean']:.1f} [{cell['ci_low']:.1f}, {cell['ci_high']:.1f}] (n={cell['n_ratings']})"


def _seeds(seeds: tuple[int, ...]) -> str:
    return "{" + ", ".join(str(s) for s in seeds) + "}" if seeds else "– (deterministic)"


def _ablation_scenes(data: RunData) -> int:
    return max((len(r.trials) for r in data.evals if r.suite == "ablation"), default=0)


def build(data: RunData, figure_dir: Path, n_boot: int, profile: str = "default") -> list[Section]:
    sections = []
    labels = (data.cocreate or {}).get("policy_labels", {})
    # --- co-creation
    co_rows = cocreation_table(data)
    if co_rows:
        table = Table(["Policy", "Planner", "Int.", "Nov.", "Coh.", "Semantic AVG", "Comp.", "Nov.", "Coh.", "Concerto AVG"],
                      [[labels.get(r["policy"], r["policy"]), PLANNER_LABELS.get(r["planner"], r["planner"]), *[_score(c) for c in r["semantic"]],
                        *[_score(c) for c in r["concerto"]]] for r in co_rows])
        for key in ("pi0.5", "gr00t"):
            table.rows.append([key.replace("pi0.5", "π0.5").replace("gr00t", "GR00T"), "both", NOT_RUN[key], "", "", "", "", "", "", ""])
        c = data.cocreate
        sections.append(Section(
            "Co-creation performance — computational raters (proxy)",
            [PROXY_NOTE,
             f"Sessions: {', '.join(c['sessions'])}; policy checkpoints of training seed {{{c['checkpoint_seed']}}}; panel seed {c['panel_seed']}; "
             f"{c['raters']} raters, every rater rates every clip, blinded and randomised, no rating discarded. Cells: mean [bootstrap 95% CI] (n ratings). "
             f"Rating sources in the tables: {', '.join(c['sources'])}. Krippendorff's alpha per axis: "
             + ", ".join(f"{k} {v:.2f}" for k, v in sorted(c["agreement_alpha"].items())) + ".",
             "Planners: `anchored` retrieves semantic anchors before planning (the paper's F-Qwen role); `unanchored` maps the instruction "
             "to a style by embedding similarity alone (the off-the-shelf Qwen-vl role). Neither is a Qwen model here: the VLM path "
             "(`copolicy plan --planner transformers|openai`) needs weights that are not available offline."],
            table,
            [("Policy × planner AVG scores — computational raters (proxy)", figures.cocreation_heatmaps(co_rows, labels, figure_dir / "cocreation_heatmaps.png")),
             ("Planner-side gain (anchored − unanchored) — computational raters (proxy)", figures.planner_gain(co_rows, labels, figure_dir / "planner_gain.png")),
             ("Per-axis radar, anchored planner — computational raters (proxy)", figures.axis_radar(co_rows, labels, figure_dir / "axis_radar.png"))],
        ))
        validity = c.get("validity") or {}
        if validity.get("cells"):
            cell = {(v["control"], v["group"]): v for v in validity["cells"]}
            controls = list(dict.fromkeys(v["control"] for v in validity["cells"]))
            failed = [k for k in validity["checks"] if not k["passed"]]
            sections.append(Section(
                "Listener validity: reference performances of known quality — computational raters (proxy)",
                [PROXY_NOTE,
                 "Each control (`evaluation/cocreate/controls.py`) is rendered for every planned session through the same synthesis and rated blind "
                 "in the same study" + (f", and for every session of the calibration set(s) {', '.join(c['validity_sessions'])} (a second blinded study rated by "
                                        "the same panel; no policy performs those)" if c.get("validity_sessions") else "")
                 + ". Cells pool planners and sessions: mean [bootstrap 95% CI] (n ratings); answer = intent (semantic) and "
                 "complementarity (concerto). Required: planned_clean > off_beat > {flail, monotone, wrong_key} > silence on answer and "
                 "coherence with non-overlapping CIs, echo lowest on novelty, silence ≤ 5, flail ≤ 30, monotone ≤ 35.",
                 f"Checks passed: {len(validity['checks']) - len(failed)} of {len(validity['checks'])}."
                 + ("" if not failed else " Failing: " + "; ".join(f"{k['name']} ({k['detail']})" for k in failed) + ".")],
                Table(["Control", "Answer", "Novelty", "Coherence"], [[c, *[_score(cell.get((c, g))) for g in ("answer", "novelty", "coherence")]] for c in controls]),
            ))
        executions = [e for e in c["executions"] if not e["policy"].startswith("control:")]
        exec_rows = {}
        for e in executions:
            key = (e["policy"], e["planner"])
            a, b = exec_rows.get(key, (0, 0))
            exec_rows[key] = (a + e["struck_ok"], b + e["notes"])
        sections.append(Section("Co-creation: notes struck cleanly", ["Per policy × planner, the response notes whose strike met every Acc_a criterion (what reached the listeners)."],
                                Table(["Policy", "Planner", "clean strikes / planned notes"], [[labels.get(p, p), PLANNER_LABELS.get(q, q), f"{a} / {b} ({100 * a / max(b, 1):.0f}%)"] for (p, q), (a, b) in exec_rows.items()])))
    # --- chime striking
    strike = striking_table(data, "default", n_boot)
    deltas = gmp_differences(data, "default", n_boot)
    rows = []
    for r in strike:
        if r.metrics is None:
            rows.append([r.label, "–", "–", "–", "–", "–", "–", "–", "–", r.note])
        else:
            m, d = r.metrics, deltas.get(r.row)
            rows.append([r.label, _ci(m["acc_a"]), _ci(m["acc_t"]), _ci(m["acc"], 3), _ci(m["acc_trial_mean"], 3),
                         f"{_ci(d, 3, signed=True)} ({d['n_pairs']})" if d is not None else "–", f"{r.freq_hz:.1f}", str(m["n"]), _seeds(r.seeds), ""])
    sections.append(Section(
        "Evaluation of chime striking (suite `default`)",
        ["Closed loop in simulation on held-out scenes (suite seed 1001; training scenes use collect seed 0; the default profile runs 100 per seed). Acc_a: target struck first, "
         "impulse in the audible band, nothing else touched, not muted. Acc_t: the paper's tuning accuracy from the note recogniser on the "
         "synthesised audio. Acc: Acc_a × Acc_t, product of means (paper) and mean of per-trial products. Freq = 1 / median post-command latency "
         "(batch 1, warm, 1 torch thread, one process, pooled over seeds). Cells: mean [bootstrap 95% CI over trials, pooled over seeds]. "
         "GMP − method: ΔAcc (product of means) paired on the scenes and training seeds both ran, with its bootstrap 95% CI (n pairs)."],
        Table(["Method", "Acc_a", "Acc_t", "Acc (product of means)", "Acc (mean of products)", "GMP − method ΔAcc [95% CI] (n pairs)", "Freq (Hz)", "n trials", "seeds", "note"], rows),
        [("Post-command latency per policy (log scale)", figures.latency_bars(strike, figure_dir / "latency.png")),
         ("Realised strike modes and success by mode (suite default, pooled seeds)", figures.success_by_mode(strike, figure_dir / "success_by_mode.png"))],
    ))
    gmp = next((r for r in strike if r.row == "gmp" and r.freq_hz), None)
    for row, sampling in (("diffusion", "DDPM-100"), ("diffusion_ddim10", "DDIM-10")):
        dp = next((r for r in strike if r.row == row and r.freq_hz), None)
        if gmp and dp:
            sections[-1].text.append(f"GMP responds {gmp.freq_hz / dp.freq_hz:.1f}× faster than Diffusion Policy with {sampling} sampling "
                                     f"({gmp.freq_hz:.1f} vs {dp.freq_hz:.1f} Hz, each from its own evaluation stage at 1 thread).")
    # --- errors
    errors = error_table(data, "default", n_boot)
    if errors:
        sections.append(Section("Error labels (suite `default`)", ["From simulator ground truth (`evaluation/errors.py`): E_sem — the plan's symbols not realised (wrong arm, a non-adjacent tube, "
                                "no approach); E_vis — plan followed but mislocalised (adjacent tube, or a near miss); E_exec — target struck first but the strike failed."],
                                Table(["Method", "n", "breakdown"], [[name, str(n), label_counts({"labels": counts, "n": n})] for name, counts, n in errors]),
                                [("Error-label shares", figures.error_breakdown(errors, figure_dir / "error_labels.png"))]))
    # --- ablation
    abl = ablation_table(data, n_boot)
    if any(r is not None for _, r, _ in abl):
        mark = {True: "✓", False: "–"}
        sections.append(Section(
            "Ablation study of GMP modules (suite `ablation`)",
            [f"Randomly positioned racks (suite seed 2002; {_ablation_scenes(data)} scenes), no occlusion or vibration. ΔAcc = Acc(full GMP) − Acc(variant), "
             "paired on the same scenes and training seeds (n pairs), with its bootstrap 95% CI; a variant not in the profile's train matrix reads \"not run\"."],
            Table(["ST", "DN", "GSA", "GMP head", "strike action", "Acc_a", "Acc_t", "Acc", "ΔAcc [95% CI] (n pairs)", "n", "seeds"],
                  [[*(mark[f] for f in flags), *((_ci(r.metrics["acc_a"]), _ci(r.metrics["acc_t"]), _ci(r.metrics["acc"], 3),
                                                  f"{_ci(delta, 3, signed=True)} ({delta['n_pairs']})" if delta is not None else "–", str(r.metrics["n"]), _seeds(r.seeds))
                                               if r is not None else ("not run",) * 6)] for flags, r, delta in abl]),
        ))
    # --- generalisation
    groups, gen = generalisation_table(data, n_boot)
    if gen:
        sections.append(Section(
            "Generalisation (suite `generalisation`; substitute for the paper's ManiSkill2 check)",
            ["Shifts never seen in training: the 5-tube pentatonic rack, light ×0.45, a 3 cm camera shift with a re-aim, and 4 visual-only distractor objects. "
             "Cells: Acc [95% CI] (Acc_a); n trials per cell = groups' trials × seeds."],
            Table(["Method", *groups, "seeds"], [[label, *(f"{_ci(m[g]['acc'], 3)} ({m[g]['acc_a']['mean']:.2f}; n={m[g]['n']})" if g in m else "–" for g in groups), _seeds(seeds)]
                                                 for label, m, seeds in gen]),
        ))
    # --- data scaling
    scaling = scaling_table(data, n_boot)
    if scaling:
        first = scaling[0]
        shares = " / ".join(str(p) for p in sorted({r["percent"] for r in scaling} - {100}))
        sections.append(Section(
            f"Data scaling (suite `{first['suite']}`, training seed {first['seed']})",
            [f"Each policy retrained with the same seed, steps and perception set on the first {shares} % of the training split's demonstrations "
             "(nested subsets, `copolicy train --train-percent`); the 100 % point is the training-matrix run of that seed (the striking table pools all its seeds). "
             "Cells: mean [bootstrap 95% CI over trials]."],
            Table(["Method", "demonstrations", "share", "Acc_a", "Acc", "n trials", "seed"],
                  [[r["label"], str(r["demos"]), f"{r['percent']} %", _ci(r["metrics"]["acc_a"]), _ci(r["metrics"]["acc"], 3), str(r["metrics"]["n"]), str(r["seed"])] for r in scaling]),
            [("Data scaling: striking against training demonstrations (95% CI)", figures.data_scaling(scaling, figure_dir / "data_scaling.png"))],
        ))
    # --- learnability ladder
    if data.ladder is not None:
        lad, c = data.ladder, data.ladder["consistency"]
        sections.append(Section(
            f"Learnability ladder (suite `{lad['suite']}`, seed {lad['suite_seed']}: selection data, not an evaluation suite)",
            [f"Closed-loop Acc_a [95% CI] of the scripted expert under known errors (a mis-located rack, constant joint offsets, blind = planning "
             f"for the nominal rack pose), of the privileged learner (GMP's head and training on the recorded rack pose instead of the frame: a "
             f"reference that reads the scene, not a policy) and of each policy, on the same {lad['trials']} trials. "
             f"Demonstration consistency: the operator's joint waypoints for the same tube, arm and mode in scenes {c['near_shift_m'] * 1000:g} mm "
             f"apart differ by a median {c['median_rad']:.4f} rad (p90 {c['p90_rad']:.4f}; n = {c['n']}; strike_jitter {c['strike_jitter']})."],
            Table(["Rung", "kind", "Acc_a", "n", "main failures"],
                  [[r["rung"], r["kind"], _ci(r["acc_a"]), str(r["n"]),
                    ", ".join(f"{k} {v}" for k, v in sorted(r.get("reasons", {}).items(), key=lambda kv: -kv[1]) if k != "ok") or "—"] for r in lad["rungs"]]),
            [("Learnability ladder (Acc_a, 95% CI)", figures.ladder_bars(lad["rungs"], figure_dir / "ladder.png"))],
        ))
    # --- training
    train = training_table(data)
    if train:
        sections.append(Section(
            f"Training ({profile} profile)",
            ["Same demonstrations, conditioning and budget for every policy; the copolicy policies learn the task-space strike (`action.strike`), "
             "Diffusion Policy and `gmp_joints` the H = 32 joint segment; wall time per run on this machine (2 CPU threads). "
             "Validation losses are each policy's own objective and are not comparable across policy families."],
            Table(["Policy", "stages", "parameters", "steps × batch", "wall s / run", "samples/s", "final val loss (mean ± sd)", "seeds"],
                  [[t["policy"], "+".join(t["stages"]), f"{t['parameters']:,}", f"{t['steps']} × {t['batch_size']}", f"{t['wall_s']:.0f}", f"{t['samples_per_s']:.1f}",
                    f"{t['val_loss_mean']:.3f} ± {t['val_loss_sd']:.3f}" if t["val_loss_mean"] is not None else "n/a (no val split)", _seeds(tuple(t["seeds"]))] for t in train]),
            [("Loss curves (validation; training loss where there is no val split), mean over seeds", figures.training_curves(data.curves, figure_dir / "training_curves.png"))],
        ))
    return sections


def to_markdown(sections: list[Section], title: str, preamble: list[str], figure_prefix: str = "figures") -> str:
    out = [f"# {title}", "", *[p + "\n" for p in preamble]]
    for s in sections:
        out += [f"## {s.title}", ""]
        out += [p + "\n" for p in s.text]
        if s.table is not None:
            out.append("| " + " | ".join(s.table.header) + " |")
            out.append("|" + "|".join("---" for _ in s.table.header) + "|")
            out += ["| " + " | ".join(c.replace("|", "/") for c in row) + " |" for row in s.table.rows]
            out.append("")
        for caption, png in s.figures:
            out += [f"![{caption}]({figure_prefix}/{png.name})", f"*{caption}*", ""]
    return "\n".join(out) + "\n"


def to_html(sections: list[Section], title: str, preamble: list[str]) -> str:
    def para(text: str) -> str:
        escaped = html.escape(text)
        while "**" in escaped:
            escaped = escaped.replace("**", "<strong>", 1).replace("**", "</strong>", 1)
        while "`" in escaped:
            escaped = escaped.replace("`", "<code>", 1).replace("`", "</code>", 1)
        return f"<p>{escaped}</p>"

    body = [f"<h1>{html.escape(title)}</h1>", *[para(p) for p in preamble]]
    for s in sections:
        body.append(f"<h2>{html.escape(s.title)}</h2>")
        body += [para(p) for p in s.text]
        if s.table is not None:
            body.append("<table><thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in s.table.header) + "</tr></thead><tbody>")
            body += ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in s.table.rows]
            body.append("</tbody></table>")
        for caption, png in s.figures:
            data = base64.b64encode(png.read_bytes()).decode("ascii")
            body.append(f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}"/><figcaption>{html.escape(caption)}</figcaption></figure>')
    style = ("body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}"
             "table{border-collapse:collapse;font-size:13px;margin:1em 0}th,td{border:1px solid #ccc;padding:3px 7px;text-align:left}"
             "th{background:#eee}img{max-width:100%}figcaption{font-style:italic;font-size:13px}code{background:#f3f3f3;padding:0 3px}")
    return f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title><style>{style}</style></head><body>\n' + "\n".join(body) + "\n</body></html>\n"
