"""How armrl prints: results on stdout, progress, notes, warnings and errors on stderr, each
error and warning one line (the command line's side of the one-line-error rule, README
"Commands")."""

from __future__ import annotations

import contextlib
import sys
import traceback
import warnings

import click

from armrl.errors import ArmrlWarning


class Output:
    """Where a command prints: results on stdout, progress and notes on stderr."""

    def __init__(self, verbose: int = 0, quiet: bool = False) -> None:
        root = click.get_current_context().find_root().obj or {}
        self.verbose = verbose + root.get("verbose", 0)
        self.quiet = quiet or root.get("quiet", False)
        self.bar = not self.quiet and sys.stderr.isatty()

    def result(self, text: str) -> None:
        if not self.quiet:
            click.echo(text)

    def detail(self, text: str) -> None:
        if self.verbose and not self.quiet:
            click.echo(text)

    def error(self, text: str) -> None:
        click.echo(f"armrl: error: {text}", err=True)

    def progress(self, label: str, done: int, total: int) -> None:
        """A one-line progress bar, on a terminal only."""
        if not self.bar:
            return
        width = 30
        filled = int(width * done / max(total, 1))
        line = f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {label}"
        click.echo(line[: 100].ljust(100), nl=done >= total, err=True)


@contextlib.contextmanager
def warnings_as_lines(quiet: bool):
    """Print the library's ArmrlWarnings as one line ``armrl: warning: ...`` (none with
    ``-q``); other warnings as Python prints them."""
    with warnings.catch_warnings():
        warnings.simplefilter("always", ArmrlWarning)
        previous = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None):
            if not issubclass(category, ArmrlWarning):
                previous(message, category, filename, lineno, file, line)
            elif not quiet:
                click.echo(f"armrl: warning: {' '.join(str(message).split())}", err=True)

        warnings.showwarning = show
        yield


def fail(message: str, code: int, debug: bool) -> None:
    """Print ``message`` as one line ``armrl: error: ...`` (the traceback first with
    ``--debug``) and exit with ``code``."""
    if debug:
        traceback.print_exc()
    click.echo(f"armrl: error: {' '.join(message.split())}", err=True)
    sys.exit(code)
