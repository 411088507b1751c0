"""`episodic teach`, `episodic learn`, `episodic run`: the commands that use the sim."""


import os
from dataclasses import replace
from pathlib import Path
from typing import Annotated, Any

import typer

from episodic_cli.cli.completion import app_names, cell_files, script_files
from episodic_cli.cli.help import fail_with, plugin_host
from episodic_cli.cli.options import (
    MAX_PARTS,
    MAX_SIM_TIME_S,
    LibraryOption,
    SeedOpt,
    app_name,
    seconds_in,
    whole_in,
)

BrokerOpt = Annotated[
    str | None,
    typer.Option(
        "--broker", metavar="URL",
        show_default=False,
        help="Drive a cell served on this RabbitMQ broker (`episodic cell serve`), "
        "amqp://user:pass@host:port/; needs --headless. On the command line it shows in "
        "`ps`: prefer $EPISODIC_BROKER_URL (used by headless commands) or --broker-url-file.",
    ),
]
BrokerFileOpt = Annotated[
    Path | None,
    typer.Option("--broker-url-file", metavar="FILE", show_default=False,
                 help="A file holding the broker URL, readable by its owner only (chmod 600); "
                 "needs --headless."),
]
CaFileOpt = Annotated[
    Path | None,
    typer.Option("--ca-file", help="CA certificates (PEM) to check an amqps:// --broker "
                 "against (default: the system's).", show_default=False),
]


def _library(option: Path | None, saves: str | None = None) -> Any:
    """The library; when the command ``saves`` that app, checked first that it can (exit 2)."""
    from episodic_cli.store.library import Library, LibraryError, resolve_root

    lib = Library(resolve_root(option, os.environ))
    if saves is not None:
        try:
            lib.check_writable(saves)
        except LibraryError as exc:
            fail_with(str(exc))
    return lib


def _broker(option: str | None, url_file: Path | None, headless: bool) -> str | None:
    """The broker a teach or run uses, or None for the cell in this process.

    `$EPISODIC_BROKER_URL` counts for headless commands only: a screen always drives a cell in
    this process, and a variable set for the shell must not stop it from opening."""
    from episodic_cli.cli.broker_url import ENV, BrokerUrlError, choose

    if not headless:
        if url_file is not None or option is not None:
            fail_with("--broker needs --headless: the TUI drives a cell in this process")
        return None
    try:
        return choose(option, url_file, os.environ.get(ENV))
    except BrokerUrlError as exc:
        fail_with(str(exc))


def _cell(path: Path) -> Any:
    from episodic_cli.store.cell_file import load_cell
    from episodic_cli.store.yamlio import FileError, FileErrors

    try:
        return load_cell(str(path), plugin_host().kinds)
    except (FileError, FileErrors) as exc:
        fail_with(str(exc))


def _script(path: Path) -> Any:
    from episodic_cli.learn.tutor_script import load_script
    from episodic_cli.store.yamlio import FileError, FileErrors

    try:
        return load_script(path)
    except (FileError, FileErrors) as exc:
        fail_with(str(exc))


def _load_app(library: Any, name: str) -> Any:
    from episodic_cli.store.library import LibraryError
    from episodic_cli.store.yamlio import FileError, FileErrors

    try:
        return library.load(name)
    except (LibraryError, FileError, FileErrors) as exc:
        fail_with(str(exc))


def _app_name(name: str) -> str:
    from episodic_cli.store.library import LibraryError, check_name

    try:
        return check_name(name)
    except LibraryError as exc:
        fail_with(str(exc))


def register(app: typer.Typer) -> None:
    app.command("teach")(teach)
    app.command("learn")(learn_cmd)
    app.command("run")(run)


def teach(
    cell: Annotated[Path, typer.Argument(metavar="CELL", help="The cell file (YAML).",
                                         show_default=False, autocompletion=cell_files)],
    app_name: Annotated[
        str | None,
        typer.Option("--app", metavar="APP", callback=app_name, autocompletion=app_names,
                     help="Name of the app to learn (default: the cell's name)."),
    ] = None,
    script: Annotated[
        Path | None,
        typer.Option("--script", metavar="FILE", autocompletion=script_files,
                     help="A tutor script instead of the keyboard."),
    ] = None,
    headless: Annotated[
        bool, typer.Option("--headless", help="No screen: needs --script.")
    ] = False,
    seed: SeedOpt = 0,
    add: Annotated[
        bool, typer.Option("--add", help="Add this demonstration to the app's episodes and "
                           "learn from all of them (default: the new one replaces the app).")
    ] = False,
    force: Annotated[
        bool, typer.Option("--force", help="Save the app even if it does not reproduce the "
                           "demonstration.")
    ] = False,
    max_sim_time: Annotated[
        float | None,
        typer.Option("--max-sim-time", help="Sim seconds a tutor script may take at most "
                     f"(default 14400, up to {MAX_SIM_TIME_S:.0f}).", show_default=False,
                     callback=seconds_in("--max-sim-time", 0.0, MAX_SIM_TIME_S)),
    ] = None,
    broker: BrokerOpt = None,
    broker_url_file: BrokerFileOpt = None,
    ca_file: CaFileOpt = None,
    library: LibraryOption = None,
) -> None:
    """Teach a task: lead the robot (keyboard, or a tutor script), learn the ASM, check it
    against the demonstration, save it."""
    from episodic_cli.run.teaching import NotSaved, replacing

    broker = _broker(broker, broker_url_file, headless)
    from episodic_cli.cli.teach_report import report_not_saved, report_saved

    c = _cell(cell)
    name = _app_name(app_name if app_name is not None else c.name)
    lib = _library(library, saves=name)
    kinds = plugin_host().kinds
    replaces = None if add else replacing(lib, name)
    if headless:
        if script is None:
            fail_with("teach --headless needs --script FILE (a tutor script)")
        from episodic_cli.learn.tutor import TutorError
        from episodic_cli.run.library_ops import teach_headless

        s = _script(script)
        if max_sim_time is not None:
            s = replace(s, max_sim_time=max_sim_time)
        try:
            if broker is None:
                new = teach_headless(lib, name, c, kinds, s, seed=seed, add=add, force=force)
            else:
                from episodic_cli.cli.cell_serve import remote_errors
                from episodic_cli.remote.apps import teach_headless_remote

                with remote_errors(broker):
                    new = teach_headless_remote(lib, name, c, kinds, s, broker, seed=seed,
                                                add=add, force=force,
                                                ca_file=_str_path(ca_file))
        except TutorError as exc:
            fail_with(f"the tutor script failed: {exc}", code=1)
        except NotSaved as exc:
            report_not_saved(lib, name, exc, c)
            raise typer.Exit(1) from None
        report_saved(lib, new, replaces)
        return
    from episodic_cli.run.session import Session
    from episodic_cli.tui.entry import run_teach_tui

    code = run_teach_tui(
        Session(c, kinds, seed=seed), name, lib, script=_script(script) if script else None,
        add=add, replaces=replaces,
    )
    raise typer.Exit(code)


def learn_cmd(
    app_name: Annotated[
        str, typer.Argument(metavar="APP", help="The app to learn.", autocompletion=app_names)
    ],
    episodes: Annotated[
        list[str] | None,
        typer.Argument(help="Episode files: the app's (episodes/ID.jsonl) or anywhere; a "
                       "recording cut short (.jsonl.partial) is recovered first. Default: "
                       "all of the app's.", show_default=False),
    ] = None,
    add: Annotated[
        bool, typer.Option("--add", help="Learn from the app's episodes and these.")
    ] = False,
    cell: Annotated[
        Path | None,
        typer.Option("--cell", metavar="CELL", autocompletion=cell_files,
                     help="The cell file, for an app not saved yet."),
    ] = None,
    force: Annotated[
        bool, typer.Option("--force", help="Save even if it does not reproduce its episodes.")
    ] = False,
    optimize: Annotated[
        bool, typer.Option("--optimize", help="Also save an optimised revision of the app, "
                           "not made current (`apps optimize`).")
    ] = False,
    library: LibraryOption = None,
) -> None:
    """Learn an app (again) from its episodes or from recordings, check it, save it (same
    episodes → same app file)."""
    from episodic_cli.cli.teach_report import adopt_episodes, report_learned, report_not_saved
    from episodic_cli.learn.episode import EpisodeError
    from episodic_cli.run.session import Session
    from episodic_cli.run.teaching import NotSaved, existing, relearn_checked
    from episodic_cli.store.library import LibraryError

    lib = _library(library, saves=_app_name(app_name))
    old = existing(lib, app_name)
    if old is None and lib.app_path(app_name).is_file():
        _load_app(lib, app_name)  # damaged: say how
    if old is None and cell is None:
        fail_with(f"no app {app_name!r} in {lib.root} yet: give --cell CELL (the cell the "
                  "episodes were recorded in) to learn it")
    c = _cell(cell if cell is not None else lib.cell_path(old))
    kinds = plugin_host().kinds
    try:
        refs = adopt_episodes(lib, app_name, episodes or [])
        infos = Session(c, kinds).infos
        checked, saved = relearn_checked(lib, app_name, c, kinds, infos, refs, add=add,
                                         force=force)
    except (EpisodeError, LibraryError) as exc:
        fail_with(str(exc))
    except NotSaved as exc:
        report_not_saved(lib, app_name, exc, c)
        raise typer.Exit(1) from None
    report_learned(lib, checked, saved)
    if optimize:
        from episodic_cli.cli.optimize import optimize_saved

        code = optimize_saved(lib, lib.load(app_name), c)
        if code:
            raise typer.Exit(code)


def run(
    app_name: Annotated[
        str, typer.Argument(metavar="APP", help="The app to run.", autocompletion=app_names)
    ],
    cell: Annotated[
        Path | None,
        typer.Option("--cell", metavar="CELL", autocompletion=cell_files,
                     help="Another cell with the elements."),
    ] = None,
    headless: Annotated[bool, typer.Option("--headless", help="No screen.")] = False,
    parts: Annotated[
        int | None,
        typer.Option("--parts", help=f"Stop after this many parts (1 to {MAX_PARTS}).",
                     callback=whole_in("--parts", 1, MAX_PARTS)),
    ] = None,
    max_sim_time: Annotated[
        float,
        typer.Option("--max-sim-time", help=f"Sim seconds at most (up to {MAX_SIM_TIME_S:.0f}).",
                     callback=seconds_in("--max-sim-time", 0.0, MAX_SIM_TIME_S)),
    ] = 3600.0,
    batches: Annotated[
        int,
        typer.Option("--batches", help="Run this many batches (1 to 1000): after each, the "
                     "run goes back to Init and the operator refills the infeed.",
                     callback=whole_in("--batches", 1, 1000)),
    ] = 1,
    seed: SeedOpt = 0,
    on_exception: Annotated[
        str,
        typer.Option("--on-exception", metavar="stop|continue|learn:FILE",
                     help="What an unresolved exception does: stop, continue (allow it), or "
                     "learn:TUTOR_SCRIPT (the script shows the fix)."),
    ] = "stop",
    as_json: Annotated[
        bool, typer.Option("--json", help="The run report as JSON on stdout.")
    ] = False,
    run_id: Annotated[
        str | None,
        typer.Argument(metavar="[ID]", help="With --resume: the run to go on with "
                       "(`episodic runs list`).", show_default=False),
    ] = None,
    resume: Annotated[
        bool,
        typer.Option("--resume", help="Go on with a run that was killed (needs --headless): "
                     "run ID, or the app's latest run that has not ended; with the run's own "
                     "options."),
    ] = False,
    broker: BrokerOpt = None,
    broker_url_file: BrokerFileOpt = None,
    ca_file: CaFileOpt = None,
    library: LibraryOption = None,
) -> None:
    """Run a learned app in the cell; exit 0 completed, 1 unresolved exception, 2 bad input.
    Every headless run keeps a journal (`episodic runs list`)."""
    broker = _broker(broker, broker_url_file, headless)
    if resume:
        from episodic_cli.cli.runs import resume_run

        if not headless or broker is not None:
            fail_with("--resume needs --headless, on the sim (not --broker)")
        resume_run(_library(library, saves=app_name), app_name, run_id, as_json)
        return
    if run_id is not None:
        fail_with(f"unexpected argument {run_id!r}: a run ID goes with --resume")
    # continue and learn:SCRIPT save the app as it runs
    lib = _library(library, saves=app_name if on_exception != "stop" else None)
    app = _load_app(lib, app_name)
    c = _cell(cell if cell is not None else lib.cell_path(app))
    missing = _missing(app, c)
    if missing:
        fail_with(f"{app_name} cannot run on {c.path}: " + "; ".join(missing))
    from episodic_cli.store.app_check import command_problems

    unknown = command_problems(str(lib.app_path(app_name)), app, plugin_host().kinds)
    if unknown:
        fail_with("\n".join(str(e) for e in unknown))
    if not (on_exception in ("stop", "continue") or on_exception.startswith("learn:")):
        fail_with(f"--on-exception is stop, continue or learn:SCRIPT, got {on_exception!r}")
    if on_exception.startswith("learn:"):
        _script(Path(on_exception[6:]))
    kinds = plugin_host().kinds
    if not headless:
        from episodic_cli.run.session import Session
        from episodic_cli.tui.entry import run_run_tui

        raise typer.Exit(run_run_tui(Session(c, kinds, seed=seed), app, lib, parts=parts))
    from episodic_cli.cli.runs import print_report, progress_line
    from episodic_cli.run.library_ops import run_headless

    progress = progress_line(as_json)
    options: dict[str, Any] = dict(
        parts=parts,
        max_sim_time=max_sim_time,
        seed=seed,
        on_exception=on_exception,
        progress=progress,
    )
    if batches != 1:
        if broker is not None:
            fail_with("--batches runs the cell in this process: it cannot go with --broker")
        options["batches"] = batches
    from episodic_cli.plugin_guard import stdout_to_stderr

    with stdout_to_stderr():  # plugin code runs in the sim: stdout is for the report alone
        if broker is None:
            report, _ = run_headless(lib, app, c, kinds, journal=True, **options)
        else:
            from episodic_cli.cli.cell_serve import remote_errors
            from episodic_cli.remote.apps import run_headless_remote

            with remote_errors(broker):
                report, _ = run_headless_remote(lib, app, c, kinds, broker,
                                                ca_file=_str_path(ca_file), **options)
    print_report(report, as_json)


def _str_path(path: Path | None) -> str | None:
    return None if path is None else str(path)


def _missing(app: Any, cell: Any) -> list[str]:
    kinds = plugin_host().kinds
    have = {}
    for entry in cell.elements:
        for m in kinds[entry.kind].members:
            have[m.element_name(entry.name)] = (entry.kind, m.machine.name)
    out = []
    for name, need in sorted(app.elements.items()):
        got = have.get(name)
        if got is None:
            out.append(f"no element {name!r} ({need.kind})")
        elif got != (need.kind, need.machine):
            out.append(f"{name!r} is a {got[0]}, the app needs a {need.kind}")
    return out
