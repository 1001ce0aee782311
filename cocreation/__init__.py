"""Co-creation: sessions -> planner (anchored / unanchored) -> response N^r -> performed note by
note in the simulator by a policy -> heard audio -> blinded rating panel; and the live loop.

`planner` (the music planner and its prompt, parsers and variation), `speech` (spoken
instructions), `anchors` (the semantic anchor bank and its retrieval), `ratings` (the blinded
rating study, its page and aggregation), `sessions` (session files, `session_sets/`), `perform`
(plan -> simulated, heard performance; the one scenario builder for a planned note),
`listeners` and `hearing` (computational raters: a documented proxy for the paper's expert
panel), `controls` and `validity` (the panel's validity checks), `study` (the whole planner x
policy grid, the rating tables, the summary), `live` (the planner and a policy in one loop).
"""
