"""What the experiment scripts share (imported as ``_common``: the scripts' own folder is
first on ``sys.path`` when they run as ``python experiments/NAME.py``)."""

import math

import numpy as np


def jsonable(obj):
    """``obj`` with NumPy arrays and scalars as lists and numbers, dict keys as strings
    and non-finite floats as ``None`` (JSON has no NaN or inf)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray | np.generic):
        return jsonable(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def config_document(path, overrides) -> dict:
    """The TOML document at ``path`` with ``overrides`` applied: ``{("grid", "l1", "num"):
    value}`` sets that nested key; ``None`` values (an option not given) are skipped."""
    import tomllib

    with open(path, "rb") as fh:
        doc = tomllib.load(fh)
    for keys, value in overrides.items():
        if value is not None:
            table = doc
            for k in keys[:-1]:
                table = table[k]
            table[keys[-1]] = value
    return doc
