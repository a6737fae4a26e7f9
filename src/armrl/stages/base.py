"""What a stage is: declared parameters, inputs and outputs, one ``run``, and its command.

A stage module defines a frozen params dataclass, a ``run(ctx) -> summary`` and
one :class:`StageSpec`.  The manifest runner and the command line call the same
``run``: the runner with the task's context and paths inside the stage folder,
the command line with the paths the user named (:func:`command_context`).  The
command's options are generated from the params dataclass (``armrl.cli``), so a
default exists once.  Adding a stage with its command is one module plus one line
in ``armrl.stages.STAGES``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from armrl.envs.registry import make_env, parse_param_strings
from armrl.errors import InputDataError, ParameterError
from armrl.io.atomic import atomic_dir, atomic_write_text, check_replaceable, check_writable
from armrl.params import build_params

if TYPE_CHECKING:
    from armrl.envs.core import ArmrlEnv

InputValue = Path | tuple[Path, ...] | str | None
OUTPUT_MARK = ".armrl-output.json"
"""Left in a command's folder of outputs (``learn -o DIR``): armrl wrote it and may
replace it (:func:`armrl.io.atomic.check_replaceable`)."""
Progress = Callable[[int, int], None]  # (done, total)


@dataclass(frozen=True)
class InputSpec:
    """A named input of a stage: a file or folder produced upstream or given by the user.

    Attributes
    ----------
    help : what the input is.
    optional : the stage runs without it.
    many : on the command line the option may be repeated (the files are joined in order).
    words : words accepted instead of a path (e.g. ``"true"``: the true reward).
    manifest_only : not offered on the command line (where a repeated option says it).
    """

    help: str
    optional: bool = False
    many: bool = False
    words: tuple[str, ...] = ()
    manifest_only: bool = False


@dataclass(frozen=True)
class StageContext:
    """Everything a stage run gets: where it is, what it reads, where it writes.

    Attributes
    ----------
    task : task name (None on the command line); domain, env_params : the task's
        environment (domain None when the stage was given none).
    params : the stage's validated params dataclass.
    inputs : input name -> path, tuple of paths (a repeated option), one of the
        input's ``words``, or None (an unbound optional input).
    outputs : output name -> path to write, or None where nobody asked for it (the
        command line writes only what ``-o`` names); the manifest runner gives every
        output, inside a temporary folder renamed into place once the stage succeeds.
    seed : this stage's seed (the manifest's derives from its seed, task and stage).
    progress : called as ``progress(done, total)`` by long loops, if given.
    trusted_domain : ``domain`` was typed by the user (``--env``), so it may be a
        ``gym:<module>:<id>`` (docs/security.md); a manifest's may not.
    timings : name -> seconds (or a rate) the stage measured: printed by its command and
        kept in the stage folder's unhashed ``timings.json``, never in an output or the
        summary, so that reruns give the same bytes (docs/design.md, "Rerun identity").
    """

    task: str | None
    domain: str | None
    env_params: dict[str, Any]
    params: Any
    inputs: dict[str, InputValue]
    outputs: dict[str, Path | None]
    seed: int
    progress: Progress | None = None
    trusted_domain: bool = False
    timings: dict[str, float] = field(default_factory=dict)

    def make_env(self) -> ArmrlEnv:
        """The task's environment."""
        if self.domain is None:
            raise ParameterError("this stage needs an environment (--env NAME --param K=V)")
        return make_env(self.domain, trusted=self.trusted_domain, **self.env_params)

    def rng(self) -> np.random.Generator:
        """A fresh generator from this stage's seed."""
        return np.random.default_rng(self.seed)

    def paths(self, *names: str) -> list[Path]:
        """Every path bound to the inputs ``names``, in order (unbound ones skipped)."""
        out: list[Path] = []
        for name in names:
            value = self.inputs.get(name)
            out += list(value) if isinstance(value, tuple) else [value] if value else []
        return out


@dataclass(frozen=True)
class Command:
    """How a stage is offered as an ``armrl`` subcommand.

    Attributes
    ----------
    name : the command (``"synth-logs"``; ``"models add"`` inside a group).
    examples : the examples printed under ``--help``.
    output : the output that ``-o`` names; ``"*"``: ``-o`` is a folder holding every
        output under its stage file name; None: no ``-o``.
    output_help : help of ``-o``; output_required : whether ``-o`` must be given.
    output_kind : what ``-o`` must be: ``"file"``, ``"folder"`` or ``"any"`` (checked
        before the run, so a wrong ``-o`` costs no computation).
    env : the command takes ``--env NAME`` and ``--param KEY=VALUE``.
    argument : the input given as a positional argument.
    in_place : the argument is a folder the stage updates in place (its input if it
        exists, and its output).
    fixed : params the command sets itself and does not offer (e.g. no task to select).
    options : param or input name -> its option names, where they are not ``--<name>``
        (e.g. ``("--jobs", "-j")`` for ``n_jobs``).
    seeded : the command takes ``--seed``.
    render : ``render(summary, ctx)``, the run's summary as printed (default: JSON).
    """

    name: str
    examples: str = ""
    output: str | None = None
    output_help: str = ""
    output_required: bool = True
    output_kind: str = "file"
    env: bool = False
    argument: str | None = None
    in_place: bool = False
    fixed: Mapping[str, Any] = field(default_factory=dict)
    options: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    seeded: bool = True
    render: Callable[[dict, StageContext], str] = lambda summary, ctx: json.dumps(
        summary, sort_keys=True)

    def option(self, name: str) -> tuple[str, ...]:
        """The command-line option names of a param or input (the long one first)."""
        return self.options.get(name, ("--" + name.replace("_", "-"),))


@dataclass(frozen=True)
class StageSpec:
    """A registered stage kind.

    Attributes
    ----------
    name : registry name, used by ``uses:`` in manifests.
    help : one line on what it computes (the command's help too).
    params : frozen dataclass of parameters (with defaults and ``constraints``).
    run : ``run(ctx) -> summary`` (a small JSON-able dict recorded in stage.json).
    outputs : output name -> file or folder name inside the stage folder.
    inputs : input name -> InputSpec.
    command : how it is offered on the command line (None: manifests only).
    domains : the only domains the stage works on (``synth_logs`` and ``preprocess``: the
        arm's raw haptic logs); empty: any.  A manifest of another domain is refused.
    """

    name: str
    help: str
    params: type
    run: Callable[[StageContext], dict]
    outputs: dict[str, str]
    inputs: dict[str, InputSpec] = field(default_factory=dict)
    command: Command | None = None
    domains: tuple[str, ...] = ()


def command_context(spec: StageSpec, values: Mapping[str, Any],
                    inputs: Mapping[str, str | Iterable[str] | None], *,
                    output: str | None = None, env: str | None = None,
                    env_params: Iterable[str] = (), seed: int = 0,
                    progress: Progress | None = None) -> StageContext:
    """The context of one stage run from the command line.

    Parameters
    ----------
    values : the params the user gave (strings are converted; absent: the default).
    inputs : input name -> path, repeated paths or one of the input's words.
    output : the ``-o`` path (see :attr:`Command.output`).
    env, env_params : ``--env`` and its ``--param KEY=VALUE`` strings.
    """
    cmd = spec.command
    try:
        params = build_params(spec.params, {**values, **cmd.fixed}, f"armrl {cmd.name}")
    except ParameterError as exc:  # name the option the user typed, not the field
        name = next((n for n in values if f"parameter '{n}'" in str(exc)), None)
        if name is None:
            raise
        raise ParameterError(str(exc).replace(f"parameter '{name}'",
                                              f"option {cmd.option(name)[0]}")) from None
    bound = {name: _input(spec.inputs[name], value) for name, value in inputs.items()}
    if output is not None and not cmd.in_place:
        _refuse_input_as_output(cmd, bound, Path(output))
    outputs: dict[str, Path | None] = dict.fromkeys(spec.outputs)
    if cmd.in_place:
        folder = Path(bound[cmd.argument])
        bound[cmd.argument] = folder if folder.exists() else None
        outputs[cmd.output] = folder
    elif output is not None and cmd.output == "*":
        check_replaceable(output, OUTPUT_MARK, f"an 'armrl {cmd.name}' output folder")
        outputs = {name: Path(output) / rel for name, rel in spec.outputs.items()}
    elif output is not None:
        outputs[cmd.output] = Path(output)
    for path in outputs.values():  # before the computation, not after it
        if path is not None:
            check_writable(path)
    env_kwargs = parse_param_strings(env_params) if env else {}
    return StageContext(task=None, domain=env, env_params=env_kwargs, params=params,
                        inputs=bound, outputs=outputs, seed=seed, progress=progress,
                        trusted_domain=True)


def run_command(spec: StageSpec, ctx: StageContext) -> dict:
    """Run a stage for its command; returns its summary.

    A folder of every output (:attr:`Command.output` ``"*"``) is written whole, as a
    manifest's stage folder is: into a temporary sibling that replaces the folder once
    the stage succeeded (with the marker :data:`OUTPUT_MARK` that lets a later run
    replace it), so a failure part-way (a full disk) leaves the old folder, never one
    mixing two runs' files.  ``ctx`` keeps the paths the user named (for the message).
    """
    if spec.command.output != "*" or not any(ctx.outputs.values()):
        return spec.run(ctx)
    folder = next(p for p in ctx.outputs.values() if p is not None).parent
    with atomic_dir(folder) as tmp:
        summary = spec.run(replace(ctx, outputs={name: tmp / path.name
                                                 for name, path in ctx.outputs.items()}))
        atomic_write_text(tmp / OUTPUT_MARK, json.dumps(
            {"written_by": f"armrl {spec.command.name}"}) + "\n")
    return summary


def _refuse_input_as_output(cmd: Command, bound: Mapping[str, InputValue], output: Path
                             ) -> None:
    """``-o`` must not be an input of the command, nor a folder holding one (it would be
    replaced before, or while, being read): ``irl --expert d.parquet -o d.parquet``."""
    for name, value in bound.items():
        for path in value if isinstance(value, tuple) else (value,):
            if isinstance(path, Path) and _same_or_inside(path, output):
                option = name.upper() if name == cmd.argument else cmd.option(name)[0]
                raise InputDataError(f"{output}: is (or holds) {path}, the input {option} of "
                                     "this command; write the output elsewhere")


def _same_or_inside(path: Path, folder: Path) -> bool:
    """``path`` is ``folder`` (also through a link) or lies inside it."""
    if path.exists() and folder.exists() and os.path.samefile(path, folder):
        return True
    return folder.resolve() in path.resolve().parents


def _input(spec: InputSpec, value: str | Iterable[str] | None) -> InputValue:
    if value is None or value == ():
        return None
    if isinstance(value, str):
        return value if value in spec.words else Path(value)
    return tuple(Path(v) for v in value)
