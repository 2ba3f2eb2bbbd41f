"""Studies on top of the models: sweeps, dispersions, statistics.

Sweeps (:func:`run_sweep`) evaluate one per-member function over a batch of parameter
sets, chunked, sharded over every JAX device, resumable from an output folder, with
results as an :class:`xarray.Dataset`. TOML configs (:func:`load_config`,
:func:`run_config`) drive them from the command line: ``tether-jax sweep CONFIG.toml
[--out DIR]``; the models a config names are registered with :func:`register_model`
(built in: ``oscillator``, ``tow``, ``deploy``). Gradient-based design is
:mod:`tether_jax.design`.
"""

from ._batch import MEMBER as MEMBER
from ._batch import failed_members as failed_members
from ._batch import stack_members as stack_members
from ._batch import unstack_members as unstack_members
from ._config import SweepConfig as SweepConfig
from ._config import SweepConfigError as SweepConfigError
from ._config import load_config as load_config
from ._config import parse_config as parse_config
from ._config import run_config as run_config
from ._dispersions import AbstractDistribution as AbstractDistribution
from ._dispersions import Fixed as Fixed
from ._dispersions import LogNormal as LogNormal
from ._dispersions import Normal as Normal
from ._dispersions import TruncatedNormal as TruncatedNormal
from ._dispersions import Uniform as Uniform
from ._dispersions import distribution_from_dict as distribution_from_dict
from ._dispersions import draw as draw
from ._dispersions import grid as grid
from ._models import Option as Option
from ._models import SweepModel as SweepModel
from ._models import get_model as get_model
from ._models import model_names as model_names
from ._models import register_model as register_model
from ._statistics import running_proportion as running_proportion
from ._statistics import wilson_interval as wilson_interval
from ._store import SweepMismatchError as SweepMismatchError
from ._store import load_sweep as load_sweep
from ._sweep import SweepResult as SweepResult
from ._sweep import run_sweep as run_sweep
