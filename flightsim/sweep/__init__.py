"""Parameter sweeps and Monte Carlo runs on Dask: ``flightsim sweep SWEEP.toml --out DIR``.

One concept a module:

- :mod:`~flightsim.sweep.spec`: the sweep file (models, :func:`load_sweep`, the checks before any run);
- :mod:`~flightsim.sweep.plan`: the run list (:class:`Run`, :func:`run_seed`, :func:`expand_runs`);
- :mod:`~flightsim.sweep.tasks`: one run on a worker (:func:`execute_run`, the tasks, the error rows);
- :mod:`~flightsim.sweep.store`: the output directory (parts, ``results.parquet``, resuming);
- :mod:`~flightsim.sweep.cluster`: the Dask cluster or this process (:func:`dask_client`);
- :mod:`~flightsim.sweep.engine`: the driver (:func:`run_sweep`, :class:`SweepReport`).

Every name is importable from ``flightsim.sweep`` as well.
"""

# the configuration functions and UserError are importable from here too (callers take dump_toml from here)
from flightsim.config import StrictModel, apply_overrides, dump_toml, load_toml, toml_literal, validate
from flightsim.errors import UserError
from flightsim.sweep.cluster import dask_client
from flightsim.sweep.engine import SweepReport, run_sweep
from flightsim.sweep.plan import Run, expand_runs, run_seed
from flightsim.sweep.spec import (
    ChoiceDistribution,
    Distribution,
    NormalDistribution,
    Parameter,
    Scalar,
    Sweep,
    SweepFile,
    SweepSection,
    UniformDistribution,
    load_sweep,
)
from flightsim.sweep.store import (
    LEADING_COLUMNS,
    PARTS_DIR,
    RESERVED_COLUMNS,
    RESOLVED_NAME,
    RESULTS_NAME,
    RUN_LIST_NAME,
    RUNS_DIR,
    SCHEMA_VERSION,
    STATUS_COLUMNS,
    assemble_results,
    part_path,
    write_part,
)
from flightsim.sweep.tasks import (
    error_row,
    execute_run,
    flatten_scalars,
    one_line,
    resolve_task,
    run_params,
    scenario_task,
)

__all__ = [
    "LEADING_COLUMNS",
    "PARTS_DIR",
    "RESERVED_COLUMNS",
    "RESOLVED_NAME",
    "RESULTS_NAME",
    "RUNS_DIR",
    "RUN_LIST_NAME",
    "SCHEMA_VERSION",
    "STATUS_COLUMNS",
    "ChoiceDistribution",
    "Distribution",
    "NormalDistribution",
    "Parameter",
    "Run",
    "Scalar",
    "StrictModel",
    "Sweep",
    "SweepFile",
    "SweepReport",
    "SweepSection",
    "UniformDistribution",
    "UserError",
    "apply_overrides",
    "assemble_results",
    "dask_client",
    "dump_toml",
    "error_row",
    "execute_run",
    "expand_runs",
    "flatten_scalars",
    "load_sweep",
    "load_toml",
    "one_line",
    "part_path",
    "resolve_task",
    "run_params",
    "run_seed",
    "run_sweep",
    "scenario_task",
    "toml_literal",
    "validate",
    "write_part",
]
