"""tether_jax: a differentiable JAX simulator of space tether systems.

Two physics cores share the mechanics (:mod:`tether_jax.mechanics`), the solver
wrapper (:mod:`tether_jax.solve`) and the orbital environment
(:mod:`tether_jax.environment`):

- :mod:`tether_jax.tow`: a tug towing a rigid debris with fuel slosh on a tether
  (planar and spatial);
- :mod:`tether_jax.tether`: deployment of a massive tether as N beads;
- :mod:`tether_jax.studies`: sweeps, dispersions and statistics;
- :mod:`tether_jax.design`: gradient-based design of the tow, the deployment and the burn.

Importing the package enables float64 in JAX (see :mod:`tether_jax._config`). The
subpackages are imported on first access (``tether_jax.tow`` etc.).
"""

import importlib

from . import _config as _config  # float64 policy: must run before anything is traced
from ._config import require_x64 as require_x64
from ._config import set_cpu_threads as set_cpu_threads
from .solve import ODESolution as ODESolution
from .solve import integrate as integrate

__version__ = "0.1.0"

_SUBPACKAGES = (
    "environment", "tether", "tow", "studies", "design", "solve", "mechanics", "lagrangian",
)


def __getattr__(name):
    if name in _SUBPACKAGES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_SUBPACKAGES])
