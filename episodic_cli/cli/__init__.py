"""The `episodic` command line: `main.py` is the Typer root (the console script's entry point),
one module per command group (`teach_run`, `apps`, `episodes`, `runs`, `plugins`, `cell_serve`,
`export`, `optimize`), the helpers they share (`help`, `options`, `coerce`, `completion`,
`broker_url`) and the text views (`cell_text`, `teach_report`).

Nothing is imported here: `python -m episodic_cli.cli.cell_serve` and every command start from
this package, and heavy modules (sim, TUI, learner) are imported inside the commands.
"""
