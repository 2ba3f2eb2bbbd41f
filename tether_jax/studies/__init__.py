"""Studies on top of the models: sweeps, dispersions, gradient-based design.

Sweeps (:mod:`tether_jax.studies.sweep`) evaluate one per-member function over a batch of
parameter sets, chunked, sharded over every JAX device, resumable from an output folder,
with results as an :class:`xarray.Dataset`. TOML configs (:mod:`tether_jax.studies.config`)
drive them from the command line: ``tether-jax sweep CONFIG.toml [--out DIR]``.
"""

from .config import (
    load_config as load_config,
    parse_config as parse_config,
    run_config as run_config,
    SweepConfig as SweepConfig,
    SweepConfigError as SweepConfigError,
)
from .dispersions import (
    AbstractDistribution as AbstractDistribution,
    distribution_from_dict as distribution_from_dict,
    draw as draw,
    Fixed as Fixed,
    grid as grid,
    LogNormal as LogNormal,
    Normal as Normal,
    TruncatedNormal as TruncatedNormal,
    Uniform as Uniform,
)
from . import deploy as _deploy  # noqa: F401  (registers the "deploy" sweep model)
from . import tow as _tow  # noqa: F401  (registers the "tow" sweep model)
from .models import (
    get_model as get_model,
    model_names as model_names,
    Option as Option,
    register_model as register_model,
    SweepModel as SweepModel,
)
from .statistics import (
    running_proportion as running_proportion,
    wilson_interval as wilson_interval,
)
from .sweep import (
    failed_members as failed_members,
    load_sweep as load_sweep,
    MEMBER as MEMBER,
    run_sweep as run_sweep,
    stack_members as stack_members,
    SweepMismatchError as SweepMismatchError,
    SweepResult as SweepResult,
    unstack_members as unstack_members,
)
