"""tether_jax: a differentiable JAX simulator of space tether systems.

Two physics cores share the mechanics (:mod:`tether_jax.lagrangian`), the solver
wrapper (:mod:`tether_jax.solve`) and the orbital environment
(:mod:`tether_jax.environment`):

- :mod:`tether_jax.tow`: a tug towing a rigid debris with fuel slosh on a tether;
- :mod:`tether_jax.tether`: deployment of a massive tether as N beads.

Importing the package enables float64 in JAX (see :mod:`tether_jax._config`).
"""

from . import _config as _config  # noqa: F401  (float64 policy, must run first)
from . import environment as environment
from . import tether as tether
from . import tow as tow
from ._config import require_x64 as require_x64
from .solve import integrate as integrate, ODESolution as ODESolution

__version__ = "0.1.0"
