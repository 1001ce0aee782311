"""Co-creation study: sessions -> planner (anchored / unanchored) -> response N^r -> performed
note by note in the simulator by a policy -> heard audio -> blinded rating panel.

`sessions` (session files), `perform` (plan -> simulated, heard performance), `listeners`
(computational raters: a documented proxy for the paper's expert panel), `study` (the whole
planner x policy grid, the rating tables, the summary).
"""
