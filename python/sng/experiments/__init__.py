"""The paper's tables reproduced in this project's world (`python reproduce.py --table ...`).

specs.py: what each table holds (recipes, evaluation variants, columns) and the budgets;
runs.py: training runs keyed by config + data hash (resumable, reused), exports;
frozen.py: the shared frozen vision encoder with cached tokens (the full budget's shortcut);
measure.py: the exported files and reference planners evaluated, per-sample / per-route rows;
stats.py: mean over seeds with a two-level (scene cluster x seed) bootstrap interval;
tables.py: the table JSON, markdown, plot, findings and the docs page;
cli.py: the command line. Reference: README.md beside this file.
"""
