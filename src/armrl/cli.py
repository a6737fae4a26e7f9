"""The ``armrl`` command line: parse, call the library, print.

Each stage with a :class:`~armrl.stages.base.Command` becomes a subcommand whose
options are generated from the stage's params dataclass (name, type, default,
choices and the docstring's ``Attributes`` text), so a default exists once: in
the dataclass.  The command builds the stage's context from the paths given
(:func:`armrl.stages.base.command_context`) and calls the same ``run`` as the
manifest runner.

Errors the user caused are ``ArmrlError``s raised by the library; the group
prints them as one line ``armrl: error: ...`` and exits 2 (``--debug`` shows the
traceback).
"""

from __future__ import annotations

import json
import sys
import typing

import click

from armrl import __version__
from armrl.console import Output, fail, warnings_as_lines
from armrl.envs.registry import ENVS
from armrl.errors import ArmrlError, os_error_message
from armrl.params import FieldSpec, field_specs
from armrl.stages import STAGES, StageSpec, command_context, run_command


class StageGroup(click.Group):
    """A group whose stage commands are built from their :class:`StageSpec` when first
    asked for (``stages``: command name -> spec); its help lists them from the specs'
    help, so that ``armrl --help`` builds no stage's options (docs/design.md §14)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.stages: dict[str, StageSpec] = {}

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted({*self.commands, *self.stages})

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in self.commands and name in self.stages:
            self.add_command(stage_command(self.stages[name]))
        return self.commands.get(name)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        names = self.list_commands(ctx)
        limit = formatter.width - 6 - max(map(len, names))
        rows = [(name, self.commands[name].get_short_help_str(limit) if name in self.commands
                 else click.utils.make_default_short_help(self.stages[name].help, limit))
                for name in names]
        with formatter.section("Commands"):
            formatter.write_dl(rows)


class ArmrlGroup(StageGroup):
    """The command group; its ``main`` turns user errors into one line and exit code 2."""

    def main(self, args=None, prog_name=None, **kwargs):
        args = list(sys.argv[1:] if args is None else args)
        debug = "--debug" in args
        kwargs.pop("standalone_mode", None)
        quiet = "-q" in args or "--quiet" in args
        try:
            with warnings_as_lines(quiet):
                code = super().main(args=args, prog_name=prog_name or "armrl",
                                    standalone_mode=False, **kwargs)
        except click.UsageError as exc:
            hint = f" (see 'armrl {exc.ctx.info_name} --help')" if exc.ctx and exc.ctx.parent \
                else ""
            fail(exc.format_message() + hint, 2, debug)
        except (click.Abort, KeyboardInterrupt):
            fail("interrupted", 130, debug)
        except ArmrlError as exc:
            fail(str(exc), exc.exit_code, debug)
        except (OSError, MemoryError) as exc:  # the machine's errors: one line, or a bug
            message = os_error_message(exc)
            if message is None:
                raise
            fail(message, 2, debug)
        sys.exit(code if isinstance(code, int) else 0)


def _common(f):
    f = click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors.")(f)
    f = click.option("-v", "--verbose", count=True, help="Print more (repeat for more).")(f)
    return f


@click.group(cls=ArmrlGroup,
             context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="armrl")
@click.option("--debug", is_flag=True, help="Show tracebacks of errors.")
@_common
@click.pass_context
def cli(ctx: click.Context, debug: bool, verbose: int, quiet: bool) -> None:
    """armrl: learn control from human demonstrations and carry it from task to task.

    Each stage of the thesis pipeline is a subcommand reading and writing
    Parquet and joblib files; `armrl run MANIFEST.yaml` chains them make-style.
    """
    ctx.obj = {"verbose": verbose, "quiet": quiet}


@cli.group(cls=StageGroup, epilog="""\b
Examples:
  armrl models add lib/ --samples k3.0.parquet --reward reward.joblib --name k3.0
  armrl models match lib/ --samples a.parquet --samples b.parquet --kind transition --json
  armrl models show lib/
""")
def models():
    """Model lists of past tasks: add, match against new transitions, show (Ch. 6)."""


# -- stage commands, generated -------------------------------------------------------------
def stage_command(spec: StageSpec) -> click.Command:
    """The subcommand of a stage: its inputs, ``-o``, ``--env``, ``--seed`` and one option
    per field of its params dataclass (absent: the dataclass default)."""
    cmd = spec.command
    fields = field_specs(spec.params, skip=cmd.fixed)

    def callback(**kw):
        out = Output(kw.pop("verbose"), kw.pop("quiet"))
        ctx = command_context(
            spec, {f.name: kw[f"p_{f.name}"] for f in fields if kw[f"p_{f.name}"] is not None},
            {name: kw[f"i_{name}"] for name in spec.inputs if f"i_{name}" in kw},
            output=kw.get("output"), env=kw.get("env"), env_params=kw.get("param", ()),
            seed=kw.get("seed", 0),
            progress=lambda done, total: out.progress(spec.name, done, total))
        summary = run_command(spec, ctx)
        out.result(json.dumps(summary, sort_keys=True) if kw["as_json"]
                   else cmd.render(summary, ctx))

    params = [*_input_params(spec), *(_param_option(cmd.option(f.name), f) for f in fields)]
    if cmd.output and not cmd.in_place:
        path = click.Path(dir_okay=cmd.output_kind != "file", file_okay=cmd.output_kind != "folder")
        params.append(click.Option(["-o", "--output", "output"], required=cmd.output_required,
                                   type=path, help=cmd.output_help))
    if cmd.env:
        params += [click.Option(["--env", "env"], required=True,
                                help=f"Environment: {', '.join(ENVS)} or gym:<id>."),
                   click.Option(["--param", "param"], multiple=True, metavar="KEY=VALUE",
                                help="Environment parameter (repeatable), e.g. resistance=3.0.")]
    if cmd.seeded:
        params.append(click.Option(["--seed", "seed"], type=click.IntRange(min=0), default=0,
                                   show_default=True, help="Random seed (>= 0)."))
    params.append(click.Option(["--json", "as_json"], is_flag=True,
                               help="Print the summary (what a manifest run records) as JSON."))
    command = click.Command(cmd.name.split()[-1], callback=callback, params=params,
                            help=spec.help, epilog="\b\nExamples:\n" + cmd.examples)
    return _common(command)


def _input_params(spec: StageSpec) -> list[click.Parameter]:
    cmd = spec.command
    out: list[click.Parameter] = []
    for name, inp in spec.inputs.items():
        if name == cmd.argument:
            out.append(click.Argument([f"i_{name}"], metavar=name.upper()))
        elif not inp.manifest_only:
            out.append(click.Option([*cmd.option(name), f"i_{name}"], multiple=inp.many,
                                    required=not inp.optional,
                                    metavar="|".join(["PATH", *inp.words]),
                                    help=inp.help[0].upper() + inp.help[1:] + "."))
    return out


def _param_option(options: tuple[str, ...], f: FieldSpec) -> click.Option:
    if f.kind is bool:
        return click.Option([f"{options[0]}/--no-{options[0][2:]}", f"p_{f.name}"],
                            default=None, help=f.help)
    kind = click.Choice(list(f.choices)) if f.choices else \
        {int: click.INT, float: click.FLOAT}.get(f.kind, click.STRING)
    metavar = "V1,V2,..." if typing.get_origin(f.kind) is tuple else None
    return click.Option([*options, f"p_{f.name}"], type=kind, default=None, metavar=metavar,
                        help=f.help)


for _spec in STAGES.values():
    if _spec.command:
        (models if _spec.command.name.startswith("models ") else cli).stages[
            _spec.command.name.split()[-1]] = _spec


# -- commands that are not stages ----------------------------------------------------------
EPILOG_RUN = """\b
Examples:
  armrl run configs/quickstart.yaml
  armrl run configs/quickstart.yaml --dry-run
  armrl run configs/quickstart.yaml --only random --force
  armrl run configs/quickstart.yaml --jobs 2 --backend dask
"""


@cli.command(epilog=EPILOG_RUN)
@click.argument("manifest", type=click.Path(dir_okay=False))
@click.option("--dry-run", is_flag=True, help="Say what would run; run nothing.")
@click.option("--force", is_flag=True, help="Re-run the selected stages even if up to date.")
@click.option("--only", multiple=True, metavar="STAGE",
              help="Run only this stage (name, or TASK/STAGE; repeatable).")
@click.option("--jobs", "-j", type=int, default=1, show_default=True,
              help="Independent stages run in parallel on this many workers.")
@click.option("--backend", type=click.Choice(["loky", "dask"]), default="loky",
              show_default=True, help="Parallel backend.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Dask scheduler address (with --backend dask; default a local cluster).")
@click.option("--wait", is_flag=True,
              help="If another armrl run holds this run's folder, wait for it (default: "
                   "refuse, exit code 3).")
@_common
def run(manifest, dry_run, force, only, jobs, backend, scheduler, wait, verbose, quiet):
    """Run a manifest's task sequence, re-running only what changed."""
    from armrl.pipeline import run as run_manifest

    out = Output(verbose, quiet)
    report = run_manifest(manifest, force=force, only=only, dry_run=dry_run, jobs=jobs,
                          backend=backend, scheduler=scheduler, progress=out.progress,
                          wait=wait)
    for channel, text in report.lines(dry_run):
        getattr(out, channel)(text)
    sys.exit(report.exit_code)


@cli.command("status")
@click.argument("manifest", type=click.Path(dir_okay=False))
@_common
def status_command(manifest, verbose, quiet):
    """Say for each task's stage whether it is up to date and, if not, why."""
    from armrl.pipeline import status, status_lines

    out = Output(verbose, quiet)
    for line in status_lines(status(manifest)):
        out.result(line)


@models.command("show")
@click.argument("library", type=click.Path(file_okay=False))
@_common
def models_show(library, verbose, quiet):
    """List a library's models, their sizes and what made them."""
    from armrl.stages.models import describe_library

    Output(verbose, quiet).result(describe_library(library))


@cli.command()
@click.argument("run_dir", type=click.Path(file_okay=False))
@click.option("-o", "--output", type=click.Path(file_okay=False), default=None,
              help="Folder for the PNG files and index.html [default: RUN_DIR/report].")
@_common
def report(run_dir, output, verbose, quiet):
    """Draw a run's learning curves and trajectories (PNG) and an HTML page."""
    from armrl.report import make_report

    files = make_report(run_dir, output)
    out = Output(verbose, quiet)
    for path in files:
        out.detail(str(path))
    out.result(f"wrote {len(files) - 1} pictures and {files[-1]}")


@cli.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--load", is_flag=True,
              help="Also unpickle artifacts to list their fields (runs code: trusted files only).")
@_common
def show(files, load, verbose, quiet):
    """Summarise transitions (.parquet) or artifacts (.joblib, from the sidecar), checking them."""
    from armrl.io.describe import describe_file

    out = Output(verbose, quiet)
    for path in files:
        out.result(describe_file(path, load=load))


@cli.command()
@_common
def envs(verbose, quiet):
    """List the registered environments and their parameters."""
    from armrl.envs import describe_envs

    Output(verbose, quiet).result(describe_envs())


def main() -> None:
    """Console-script entry point."""
    cli.main()


