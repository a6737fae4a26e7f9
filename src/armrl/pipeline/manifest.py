"""Read and validate a run manifest (strict YAML: :func:`armrl.io.yamlfile.load_yaml`).

Shape::

    run: quickstart            # name of the run: artifacts/<run>/...
    seed: 0                    # every stage's seed derives from it
    domain: arm                # environment registry name for all tasks
    artifacts: artifacts       # optional; folder of outputs, relative to the manifest
    tasks:                     # in order (Alg. 3.1 solves them in this order)
      - name: k0_g0528
        params: {resistance: 0.0, goal: 0.0528}   # environment parameters
        inputs: {raw: data/raw}                   # optional named files, rel. to manifest
        stages: {random: {n: 4000}}               # optional per-task stage parameters
    stages:
      - name: random           # unique stage name (a folder per task)
        uses: sample           # stage kind (registry); default: the name
        params: {n: 3000, episode_steps: 10}
        inputs: {policy: expert.policy}           # input bindings
        tasks: [k0_g0528]      # optional: the tasks it runs for (default all)

An input binding is ``STAGE.OUTPUT`` (same task), ``TASK/STAGE.OUTPUT``,
``prev/STAGE.OUTPUT`` (the previous task's; unbound for the first task, so
only for optional inputs), ``input:NAME`` (the task's ``inputs``) or
``file:PATH`` (relative to the manifest).  Every mistake is a one-line
ManifestError naming the file and the key.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from armrl.envs import resolve_params
from armrl.errors import ArmrlError, ManifestError
from armrl.io.names import SAFE_NAME_RULE, is_safe_name
from armrl.io.yamlfile import load_yaml
from armrl.params import build_params, params_dict
from armrl.stages import STAGES

_TOP = {"run": str, "seed": int, "domain": str, "artifacts": str, "tasks": list,
        "stages": list, "description": str}
_TASK = {"name": str, "params": dict, "inputs": dict, "stages": dict}
_STAGE = {"name": str, "uses": str, "params": dict, "inputs": dict, "tasks": list,
          "seed_from": str}
_REQUIRED_TOP = ("run", "seed", "domain", "tasks", "stages")


@dataclass(frozen=True)
class Binding:
    """Where one stage input comes from."""

    kind: str  # "stage" | "task_input" | "file"
    stage: str = ""  # upstream stage name (kind "stage")
    output: str = ""  # upstream output name (kind "stage")
    task: str = ""  # "" = same task, "prev" = previous task, else a task name
    name: str = ""  # task input name (kind "task_input") or path (kind "file")


@dataclass(frozen=True)
class StageDecl:
    """One entry of ``stages:``."""

    name: str
    uses: str
    params: dict[str, Any]
    inputs: dict[str, Binding]
    tasks: tuple[str, ...] | None
    where: str
    seed_from: str = ""  # draw the seed of this stage of the same task (paired runs)

    @property
    def seed_name(self) -> str:
        """The stage name its seed derives from (docs/design.md §12.3)."""
        return self.seed_from or self.name


@dataclass(frozen=True)
class TaskDecl:
    """One entry of ``tasks:``."""

    name: str
    env_params: dict[str, Any]
    inputs: dict[str, Path]
    stage_params: dict[str, dict[str, Any]]
    where: str


@dataclass(frozen=True)
class Manifest:
    """A validated manifest."""

    path: Path
    run: str
    seed: int
    domain: str
    artifacts: Path
    tasks: tuple[TaskDecl, ...]
    stages: tuple[StageDecl, ...]
    description: str = ""
    raw: dict = field(default_factory=dict, repr=False)

    @property
    def run_dir(self) -> Path:
        """``artifacts/<run>``."""
        return self.artifacts / self.run

    @property
    def lock_path(self) -> Path:
        """The lock file beside the manifest: ``<stem>.lock``."""
        return self.path.with_suffix(".lock")

    def stage_params(self, task: TaskDecl, stage: StageDecl) -> dict[str, Any]:
        """A stage's parameters for one task: the stage's, updated by the task's overrides."""
        return {**stage.params, **task.stage_params.get(stage.name, {})}


def load_manifest(path: str | os.PathLike) -> Manifest:
    """Read, parse and validate a manifest file; raises ManifestError."""
    path = Path(path)
    raw = load_yaml(path, ManifestError, "manifest")
    return parse_manifest(raw, path)


def parse_manifest(raw: Any, path: Path) -> Manifest:
    """Validate a parsed manifest document; raises ManifestError naming the key."""
    _check_keys(path, "", raw, _TOP, _REQUIRED_TOP)
    for key in ("run",):
        _check_name(path, key, raw[key])
    if raw["seed"] < 0:  # as --seed: numpy's seed sequences take non-negative integers
        raise ManifestError(f"{path}: seed: must be >= 0, got {raw['seed']}")
    try:
        resolve_params(raw["domain"], {})
    except ArmrlError as exc:
        raise ManifestError(f"{path}: domain: {exc}") from None
    base = path.parent
    artifacts = (base / raw.get("artifacts", "artifacts")).resolve()
    stages = tuple(_parse_stage(path, i, s) for i, s in enumerate(_nonempty(path, raw, "stages")))
    _unique(path, "stages", [s.name for s in stages])
    tasks = tuple(_parse_task(path, i, t, raw["domain"], base)
                  for i, t in enumerate(_nonempty(path, raw, "tasks")))
    _unique(path, "tasks", [t.name for t in tasks])
    manifest = Manifest(path=path, run=raw["run"], seed=raw["seed"], domain=raw["domain"],
                        artifacts=artifacts, tasks=tasks, stages=stages,
                        description=raw.get("description", ""), raw=raw)
    _check_references(manifest)
    return manifest


def parse_binding(path: Path, where: str, text: Any) -> Binding:
    """One input binding string (see the module docstring)."""
    if not isinstance(text, str) or not text:
        raise ManifestError(f"{path}: {where}: expected a binding string, got {text!r}")
    if text.startswith("input:"):
        return Binding("task_input", name=text[len("input:"):])
    if text.startswith("file:"):
        return Binding("file", name=text[len("file:"):])
    task, _, ref = text.rpartition("/")
    stage, dot, output = ref.partition(".")
    if not dot or not stage or not output:
        raise ManifestError(f"{path}: {where}: {text!r} is not STAGE.OUTPUT, TASK/STAGE.OUTPUT, "
                            "prev/STAGE.OUTPUT, input:NAME or file:PATH")
    return Binding("stage", stage=stage, output=output, task=task)


def _parse_stage(path: Path, i: int, raw: Any) -> StageDecl:
    where = f"stages[{i}]"
    _check_keys(path, where, raw, _STAGE, ("name",))
    name = raw["name"]
    _check_name(path, f"{where}.name", name)
    uses = raw.get("uses", name)
    if uses not in STAGES:
        raise ManifestError(f"{path}: {where}.uses: unknown stage kind {uses!r} "
                            f"(known: {', '.join(STAGES)})")
    spec = STAGES[uses]
    params = raw.get("params") or {}
    _validate_stage_params(path, f"{where}.params", spec, params)
    inputs = {}
    for key, text in (raw.get("inputs") or {}).items():
        if key not in spec.inputs:
            raise ManifestError(f"{path}: {where}.inputs.{key}: stage kind {uses!r} has no such "
                                f"input (known: {', '.join(spec.inputs) or 'none'})")
        inputs[key] = parse_binding(path, f"{where}.inputs.{key}", text)
    for key, ispec in spec.inputs.items():
        if not ispec.optional and key not in inputs:
            raise ManifestError(f"{path}: {where}.inputs.{key}: missing required input "
                                f"({ispec.help})")
    tasks = raw.get("tasks")
    if tasks is not None and not all(isinstance(t, str) for t in tasks):
        raise ManifestError(f"{path}: {where}.tasks: expected a list of task names")
    return StageDecl(name=name, uses=uses, params=params, inputs=inputs,
                     tasks=tuple(tasks) if tasks is not None else None, where=where,
                     seed_from=raw.get("seed_from", ""))


def _parse_task(path: Path, i: int, raw: Any, domain: str, base: Path) -> TaskDecl:
    where = f"tasks[{i}]"
    _check_keys(path, where, raw, _TASK, ("name",))
    _check_name(path, f"{where}.name", raw["name"])
    if raw["name"] == "prev":
        raise ManifestError(f"{path}: {where}.name: 'prev' is reserved for bindings")
    try:
        env_params = resolve_params(domain, raw.get("params") or {})
    except ArmrlError as exc:
        raise ManifestError(f"{path}: {where}.params: {exc}") from None
    inputs = {}
    for key, rel in (raw.get("inputs") or {}).items():
        if not isinstance(rel, str):
            raise ManifestError(f"{path}: {where}.inputs.{key}: expected a path string")
        inputs[key] = (base / rel).resolve()
    stage_params = raw.get("stages") or {}
    for key, value in stage_params.items():
        if not isinstance(value, dict):
            raise ManifestError(f"{path}: {where}.stages.{key}: expected a mapping of parameters")
    return TaskDecl(name=raw["name"], env_params=env_params, inputs=inputs,
                    stage_params=stage_params, where=where)


def _check_references(m: Manifest) -> None:
    """Every per-task override, binding and task list points at something that exists."""
    stages = {s.name: s for s in m.stages}
    tasks = {t.name: t for t in m.tasks}
    for task in m.tasks:
        for name, params in task.stage_params.items():
            if name not in stages:
                raise ManifestError(f"{m.path}: {task.where}.stages.{name}: no stage named "
                                    f"{name!r}")
            merged = {**stages[name].params, **params}
            _validate_stage_params(m.path, f"{task.where}.stages.{name}",
                                   STAGES[stages[name].uses], merged)
    for stage in m.stages:
        domains = STAGES[stage.uses].domains
        if domains and m.domain not in domains:
            raise ManifestError(f"{m.path}: {stage.where} ({stage.name!r}): stage kind "
                                f"{stage.uses!r} works on the {' and '.join(domains)} domain "
                                f"only (raw haptic logs), not on the manifest's domain "
                                f"{m.domain!r}")
        for t in stage.tasks or ():
            if t not in tasks:
                raise ManifestError(f"{m.path}: {stage.where}.tasks: no task named {t!r}")
        if stage.seed_from and stage.seed_from not in stages:
            raise ManifestError(f"{m.path}: {stage.where}.seed_from: no stage named "
                                f"{stage.seed_from!r}")
        for key, b in stage.inputs.items():
            where = f"{m.path}: {stage.where}.inputs.{key}"
            if b.kind == "stage":
                if b.stage not in stages:
                    raise ManifestError(f"{where}: no stage named {b.stage!r}")
                outputs = STAGES[stages[b.stage].uses].outputs
                if b.output not in outputs:
                    raise ManifestError(f"{where}: stage {b.stage!r} has no output {b.output!r} "
                                        f"(outputs: {', '.join(outputs)})")
                if b.task not in ("", "prev") and b.task not in tasks:
                    raise ManifestError(f"{where}: no task named {b.task!r}")
                if b.task == "prev" and not STAGES[stage.uses].inputs[key].optional:
                    raise ManifestError(f"{where}: prev/ leaves the first task's input unbound; "
                                        "only optional inputs may use it")
            elif b.kind == "task_input":
                for task in m.tasks:
                    if stage.tasks is None or task.name in stage.tasks:
                        if b.name not in task.inputs:
                            raise ManifestError(f"{where}: {task.where}.inputs has no "
                                                f"{b.name!r}")
                        if not task.inputs[b.name].exists():
                            raise ManifestError(f"{m.path}: {task.where}.inputs.{b.name}: "
                                                f"{task.inputs[b.name]} does not exist")
            elif not (m.path.parent / b.name).exists():
                raise ManifestError(f"{where}: file {b.name!r} does not exist")


def _validate_stage_params(path: Path, where: str, spec, params: Any) -> dict:
    if not isinstance(params, dict):
        raise ManifestError(f"{path}: {where}: expected a mapping of parameters")
    try:
        return params_dict(build_params(spec.params, params, where))
    except ArmrlError as exc:
        raise ManifestError(f"{path}: {exc}") from None


def _check_keys(path: Path, where: str, raw: Any, schema: dict[str, type],
                required: tuple[str, ...]) -> None:
    label = where or "manifest"
    if not isinstance(raw, dict):
        raise ManifestError(f"{path}: {label}: expected a mapping, got {type(raw).__name__}")
    for key, value in raw.items():
        full = f"{where}.{key}" if where else str(key)
        if key not in schema:
            raise ManifestError(f"{path}: {full}: unknown key (known: {', '.join(schema)})")
        typ = schema[key]
        if value is None and typ in (dict, list):
            continue
        if not isinstance(value, typ) or (typ is int and isinstance(value, bool)):
            raise ManifestError(f"{path}: {full}: expected {typ.__name__}, "
                                f"got {type(value).__name__} {value!r}")
    for key in required:
        if key not in raw:
            full = f"{where}.{key}" if where else key
            raise ManifestError(f"{path}: {full}: missing required key")


def _check_name(path: Path, where: str, name: str) -> None:
    """Names become folder names: they must not escape the artifacts folder."""
    if not is_safe_name(name):
        raise ManifestError(f"{path}: {where}: {name!r} is not a safe name ({SAFE_NAME_RULE}): "
                            "it would escape the artifacts folder")


def _nonempty(path: Path, raw: dict, key: str) -> list:
    if not raw[key]:
        raise ManifestError(f"{path}: {key}: needs at least one entry")
    return raw[key]


def _unique(path: Path, key: str, names: list[str]) -> None:
    seen = set()
    for name in names:
        if name in seen:
            raise ManifestError(f"{path}: {key}: duplicate name {name!r}")
        seen.add(name)
