"""The sweep models: the registry (:func:`register_model`, :func:`get_model`) and the
built-in models, registered on import: ``oscillator`` (a checkable toy), ``tow`` and
``deploy``."""

from . import _deploy as _deploy  # registers "deploy"
from . import _tow as _tow  # registers "tow"
from ._registry import Option as Option
from ._registry import SweepModel as SweepModel
from ._registry import get_model as get_model
from ._registry import model_names as model_names
from ._registry import oscillator_exact as oscillator_exact
from ._registry import oscillator_vector_field as oscillator_vector_field
from ._registry import register_model as register_model
