"""What a stage is: declared parameters, inputs and outputs, and a function.

A stage module defines a frozen params dataclass, a plain library function
(inputs and params to outputs), and one :class:`StageSpec` that adapts it
to the runner.  Adding a stage = one module plus one line in
``armrl.stages.STAGES``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armrl.envs import make_env
from armrl.envs.core import ArmrlEnv


@dataclass(frozen=True)
class InputSpec:
    """A named input of a stage: a file or folder produced upstream or given by the user."""

    help: str
    optional: bool = False


@dataclass(frozen=True)
class StageContext:
    """Everything a stage run gets: where it is, what it reads, where it writes.

    Attributes
    ----------
    task : task name; domain, env_params : the task's environment.
    params : the stage's validated params dataclass.
    inputs : input name -> path (None for an unbound optional input).
    outputs : output name -> path to write (inside a temporary folder that
        the runner renames into place once the stage succeeds).
    seed : this stage's seed, derived from the manifest seed, task and stage.
    """

    task: str
    domain: str
    env_params: dict[str, Any]
    params: Any
    inputs: dict[str, Path | None]
    outputs: dict[str, Path]
    seed: int

    def make_env(self) -> ArmrlEnv:
        """The task's environment."""
        return make_env(self.domain, **self.env_params)

    def rng(self) -> np.random.Generator:
        """A fresh generator from this stage's seed."""
        return np.random.default_rng(self.seed)


@dataclass(frozen=True)
class StageSpec:
    """A registered stage kind.

    Attributes
    ----------
    name : registry name, used by ``uses:`` in manifests.
    params : frozen dataclass of parameters (with defaults and ``constraints``).
    run : ``run(ctx) -> summary`` (a small JSON-able dict recorded in stage.json).
    outputs : output name -> file or folder name inside the stage folder.
    inputs : input name -> InputSpec.
    """

    name: str
    help: str
    params: type
    run: Callable[[StageContext], dict]
    outputs: dict[str, str]
    inputs: dict[str, InputSpec] = field(default_factory=dict)
