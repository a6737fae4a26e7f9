"""The stage registry: name -> StageSpec.  A new stage is one module plus one line here."""

from armrl.stages import (
    dataset_export,
    dataset_import,
    evaluate,
    expert,
    fqi,
    irl,
    learn,
    models,
    preprocess,
    sample,
    synth_logs,
)
from armrl.stages.base import (
    Command,
    InputSpec,
    StageContext,
    StageSpec,
    command_context,
    run_command,
)

STAGES: dict[str, StageSpec] = {
    "synth_logs": synth_logs.STAGE,
    "preprocess": preprocess.STAGE,
    "sample": sample.STAGE,
    "learn": learn.STAGE,
    "evaluate": evaluate.STAGE,
    "irl": irl.STAGE,
    "expert": expert.STAGE,
    "fqi": fqi.STAGE,
    "models": models.STAGE,
    "match": models.MATCH_STAGE,
    "import": dataset_import.STAGE,
    "export": dataset_export.STAGE,
}

__all__ = ["STAGES", "Command", "InputSpec", "StageContext", "StageSpec", "command_context",
           "run_command"]
