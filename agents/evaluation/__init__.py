"""``selfdisc eval``: per-step scoring against ground truth, scored episodes, the run plan and the report."""
