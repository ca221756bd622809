"""Evaluating runs: the metrics (one definition each), compare (bags to report), figures.
See docs/compare.md."""
