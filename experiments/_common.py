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
