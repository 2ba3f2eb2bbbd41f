"""``python -m tether_jax.cli``: the ``tether-jax`` command."""

from . import main

raise SystemExit(main())
