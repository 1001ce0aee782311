"""The paper's tables and figures from this pipeline's own runs: `collect` (read run outputs),
`tables` (table rows with n, seeds, 95% CIs), `figures` (PNG), `render` (report.md and a
self-contained report.html), `commands` (`copolicy report`)."""
