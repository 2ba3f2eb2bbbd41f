"""Studies on top of the models: sweeps, dispersions, gradient-based design.

Sweeps (:mod:`tether_jax.studies.sweep`) evaluate one per-member function over a batch of
parameter sets, chunked, sharded over every JAX device, resumable from an output folder,
with results as an :class:`xarray.Dataset`. TOML configs (:mod:`tether_jax.studies.config`)
drive them from the command line: ``tether-jax sweep CONFIG.toml [--out DIR]``.
"""

from . import deploy as _deploy  # noqa: F401  (registers the "deploy" sweep model)
from . import tow as _tow  # noqa: F401  (registers the "tow" sweep model)
from .config import SweepConfig as SweepConfig
from .config import SweepConfigError as SweepConfigError
from .config import load_config as load_config
from .config import parse_config as parse_config
from .config import run_config as run_config
from .dispersions import AbstractDistribution as AbstractDistribution
from .dispersions import Fixed as Fixed
from .dispersions import LogNormal as LogNormal
from .dispersions import Normal as Normal
from .dispersions import TruncatedNormal as TruncatedNormal
from .dispersions import Uniform as Uniform
from .dispersions import distribution_from_dict as distribution_from_dict
from .dispersions import draw as draw
from .dispersions import grid as grid
from .models import Option as Option
from .models import SweepModel as SweepModel
from .models import get_model as get_model
from .models import model_names as model_names
from .models import register_model as register_model
from .statistics import running_proportion as running_proportion
from .statistics import wilson_interval as wilson_interval
from .sweep import MEMBER as MEMBER
from .sweep import SweepMismatchError as SweepMismatchError
from .sweep import SweepResult as SweepResult
from .sweep import failed_members as failed_members
from .sweep import load_sweep as load_sweep
from .sweep import run_sweep as run_sweep
from .sweep import stack_members as stack_members
from .sweep import unstack_members as unstack_members
