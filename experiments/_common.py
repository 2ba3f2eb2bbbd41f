"""What the experiment scripts share (imported as ``_common``: the scripts' own folder is
first on ``sys.path`` when they run as ``python experiments/NAME.py``)."""

import argparse
import math
from pathlib import Path

import numpy as np


def design_parser(doc: str, out: str, *, steps: int, validation: int) -> argparse.ArgumentParser:
    """The arguments the design experiments share: ``--out`` (default ``out``), ``--steps``
    (Adam steps of the nominal design) and ``--validation`` (fresh fuel members), with the
    first line of the script's ``doc`` as the description."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--out", default=out, help=f"output folder (default {out})")
    ap.add_argument("--steps", type=int, default=steps,
                    help=f"Adam steps of the nominal design (default {steps})")
    ap.add_argument("--validation", type=int, default=validation,
                    help=f"fresh fuel members of the validation (default {validation})")
    return ap


def output_dir(args) -> Path:
    """``args.out`` as a folder that exists."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    return out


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
