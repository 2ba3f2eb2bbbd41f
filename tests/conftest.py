import jax

import tether_jax  # noqa: F401  (float64 on at import: tether_jax/_config.py)

jax.config.update("jax_numpy_rank_promotion", "raise")  # silent broadcasting becomes an error
