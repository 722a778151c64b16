"""Design studies at scale: a design space as data, sampled, evaluated in chunks, kept as Parquet.

`space` (the TOML design space, validated and sampled), `evaluation` (samples to summary rows, in
chunks, locally or on a Dask cluster: `run_sweep`), `store` (the Parquet dataset folder a killed
sweep resumes: `read_sweep`) and `pareto` (non-dominated designs). The names below are theirs.
"""
from .space import (KINDS, KIND_NAMES, DISTRIBUTIONS, SAMPLERS, STEP_RULES, TOP_KEYS, PARAMETER_KEYS, OPTION_KEYS,
                    SpaceProblem, SpaceError, Parameter, Space, load_space, batch_of)
from .evaluation import (COST_PER_MEMBER_STEP_S, MIN_TASK_S, MIN_CHUNKS, MAX_CHUNK, evaluate, evaluate_chunked,
                       SweepResult, default_chunk, run_sweep, SchedulerError)
from .store import FORMAT, MANIFEST, read_sweep
from .pareto import OBJECTIVE_SENSES, DEFAULT_OBJECTIVES, pareto_front, meets_constraints, dominating


__all__ = [
    "KINDS",
    "KIND_NAMES",
    "DISTRIBUTIONS",
    "SAMPLERS",
    "STEP_RULES",
    "TOP_KEYS",
    "PARAMETER_KEYS",
    "OPTION_KEYS",
    "SpaceProblem",
    "SpaceError",
    "Parameter",
    "Space",
    "load_space",
    "batch_of",
    "COST_PER_MEMBER_STEP_S",
    "MIN_TASK_S",
    "MIN_CHUNKS",
    "MAX_CHUNK",
    "evaluate",
    "evaluate_chunked",
    "SweepResult",
    "default_chunk",
    "run_sweep",
    "SchedulerError",
    "FORMAT",
    "MANIFEST",
    "read_sweep",
    "OBJECTIVE_SENSES",
    "DEFAULT_OBJECTIVES",
    "pareto_front",
    "meets_constraints",
    "dominating",
]
