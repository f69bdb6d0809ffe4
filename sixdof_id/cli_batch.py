"""``sixdof-id batch CONFIG DATA... --workers N --output-dir DIR [--scheduler ADDRESS]``:
the solve job on many recordings (thin click command over :mod:`sixdof_id.batch`).

Top-level imports stay light (click, stdlib): this module is imported by ``cli`` to
register the command, so ``sixdof-id --help`` must not pay for numerics.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import click

from .cli_options import format_option, solve_options


@click.command("batch")
@click.argument("config", type=click.Path(dir_okay=False))
@click.argument("data", nargs=-1, required=True)
@click.option(
    "--output-dir",
    "-d",
    "output_dir",
    required=True,
    type=click.Path(file_okay=False),
    help="Directory for one result per data file and summary.csv (created if needed).",
)
@click.option(
    "--workers",
    "-j",
    type=click.IntRange(min=1),
    default=None,
    help="Worker processes (default: the usable CPUs); 1 runs in this process.",
)
@click.option(
    "--scheduler",
    help="Run on a Dask distributed cluster at this address (tcp://host:8786); needs the "
    "dask extra and a file system shared with the workers.",
)
@solve_options
@format_option(
    "json", "csv", "markdown", "table", help="Format of each result file (.json, .csv, .md, .txt)."
)
def batch_command(config, data, output_dir, workers, scheduler, solve_args, fmt):
    """Solve many DATA files (paths or globs) with one CONFIG: one result per file in
    --output-dir, a summary table, exit 1 if any run failed or drifted."""
    from . import batch as bt
    from .cli import EXIT_EXPECT_FAILED, UserError, _load_robot, _read_expect, _run

    solve_args.check_times()
    _load_robot(config)  # a bad config is one sentence before any work
    expect, rtol, atol = solve_args.expect, solve_args.rtol, solve_args.atol
    reference = _read_expect(expect) if expect else None  # --rtol/--atol: NON_NEGATIVE
    inputs = _run(bt.expand_inputs, data)
    out_dir = Path(output_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise UserError(f"{output_dir}: is not a directory; expected --output-dir DIR")
    out_dir.mkdir(parents=True, exist_ok=True)
    names = bt.output_names(inputs, bt.SUFFIX[fmt])
    protected = {p.resolve() for p in inputs} | {Path(config).resolve()}
    if expect:
        protected.add(Path(expect).resolve())
    for nm in [*names, bt.SUMMARY_NAME]:
        if (out_dir / nm).resolve() in protected:
            raise UserError(
                f"{out_dir / nm}: refusing to overwrite an input file; choose another "
                "--output-dir or --format"
            )
    opts = solve_args.job_options(
        bt.BatchOptions, fmt=fmt, reference=reference, rtol=rtol, atol=atol
    )
    if workers is None:
        try:
            workers = len(os.sched_getaffinity(0))
        except (AttributeError, OSError):
            workers = os.cpu_count() or 1
    progress, stop = _progress(len(inputs))
    try:
        records = _run(
            bt.run_batch,
            config,
            inputs,
            out_dir,
            opts,
            workers=workers,
            scheduler=scheduler,
            progress=progress,
        )
    finally:
        stop()
    summary = bt.write_summary(records, out_dir / bt.SUMMARY_NAME)
    _print_summary(records, summary)
    if any(r.status != "ok" for r in records):
        sys.exit(EXIT_EXPECT_FAILED)


def _progress(total: int):
    """(callback, stop): a rich progress bar on stderr when it is a terminal, else quiet."""
    if not sys.stderr.isatty():
        return None, lambda: None
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    prog = Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        transient=True,
    )
    prog.start()
    task = prog.add_task("batch", total=total)

    def update(rec):
        prog.update(task, advance=1, description=Path(rec.data).name)

    return update, prog.stop


def _print_summary(records, summary: Path) -> None:
    """A rich table on a terminal; one line per failed run and the totals otherwise."""
    n_bad = sum(r.status != "ok" for r in records)
    line = (
        f"{len(records)} run(s): {len(records) - n_bad} ok, "
        f"{sum(r.status == 'failed' for r in records)} failed, "
        f"{sum(r.status == 'drifted' for r in records)} drifted; summary: {summary}"
    )
    if sys.stdout.isatty():
        from rich.console import Console
        from rich.markup import escape
        from rich.table import Table

        t = Table(title="batch summary", header_style="bold")
        for h in ("data", "status", "samples", "data residual", "closing check", "s", "error"):
            t.add_column(h, overflow="fold")
        for r in records:
            d = r.diagnostics

            def num(v):
                return "—" if v is None else f"{v:.2e}"

            style = {"ok": None, "failed": "red", "drifted": "yellow"}[r.status]
            t.add_row(
                escape(r.data),
                r.status,
                str(d.get("n_samples", "—")),
                num(d.get("data_residual_rel")),
                num(d.get("closing_check_rel_error")),
                f"{r.seconds:.2f}",
                escape(r.error),
                style=style,
            )
        con = Console(highlight=False)
        con.print(t)
        con.print(escape(line))
        return
    for r in records:
        if r.status != "ok":
            click.echo(f"{r.status}: {r.data}: {r.error}", err=True)
    click.echo(line, err=True)
