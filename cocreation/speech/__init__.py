"""Spoken instructions: offline speech recognition constrained to the project's vocabulary
(pocketsphinx's bundled US-English acoustic model), with an open-vocabulary fallback."""
