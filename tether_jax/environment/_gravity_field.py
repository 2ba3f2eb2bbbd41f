"""Geopotential coefficient sets: the built-in EGM96 (degree 8) and an ICGEM ``.gfc`` loader."""

import os

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ._egm96_data import EGM96_DEG8, EGM96_GM, EGM96_RADIUS, EGM96_TIDE_SYSTEM


class GravityField(eqx.Module):
    """Fully normalised spherical-harmonic coefficients of a geopotential model.

    Attributes:
        mu: GM of the model [m^3/s^2].
        radius: reference radius R [m].
        c: Cbar_nm, ``(nmax+1, nmax+1)`` indexed ``[n, m]``, zero for m > n; ``c[0, 0] = 1``.
        s: Sbar_nm, same shape.
        name: model name.
        tide_system: as declared by the source (``"tide_free"``, ``"zero_tide"``, ...).
    """

    mu: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    radius: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    c: Float[Array, "n1 n1"] = eqx.field(converter=jnp.asarray)
    s: Float[Array, "n1 n1"] = eqx.field(converter=jnp.asarray)
    name: str = eqx.field(static=True, default="")
    tide_system: str = eqx.field(static=True, default="unknown")

    @property
    def max_degree(self) -> int:
        """Largest degree held [-]."""
        return self.c.shape[0] - 1


def _from_rows(rows, nmax: int) -> tuple[np.ndarray, np.ndarray]:
    c = np.zeros((nmax + 1, nmax + 1))
    s = np.zeros((nmax + 1, nmax + 1))
    c[0, 0] = 1.0
    for n, m, cnm, snm in rows:
        if n <= nmax and m <= n:
            c[n, m], s[n, m] = cnm, snm
    return c, s


def egm96(max_degree: int = 8) -> GravityField:
    """The built-in EGM96 field (NASA/TP-1998-206861, tide-free) up to degree 8.

    Args:
        max_degree: keep degrees ``<= max_degree`` (0..8).

    Raises:
        ValueError: if ``max_degree`` is outside ``[0, 8]``; load a ``.gfc`` file with
            :func:`load_gfc` for larger fields.

    Example:
        >>> egm96().c[2, 0]
        Array(-0.00048417, dtype=float64)
    """
    if not 0 <= int(max_degree) <= 8:
        raise ValueError(f"`max_degree` must be in [0, 8] for the built-in EGM96 table, got "
                         f"{max_degree}; use load_gfc() for a larger field.")
    c, s = _from_rows(EGM96_DEG8, int(max_degree))
    return GravityField(mu=EGM96_GM, radius=EGM96_RADIUS, c=c, s=s, name="EGM96",
                        tide_system=EGM96_TIDE_SYSTEM)


def load_gfc(path: str | os.PathLike, max_degree: int | None = None) -> GravityField:
    """Read an ICGEM ``.gfc`` file (format icgem1.0/2.0, static ``gfc`` and ``gfct`` lines).

    Time-variable terms (``trnd``, ``acos``, ``asin``) are ignored: the field is the static
    part at the reference epoch. Unnormalised files (``norm unnormalized``) are converted.

    Args:
        path: file to read.
        max_degree: keep degrees ``<= max_degree`` (default: the file's ``max_degree``).

    Returns:
        :class:`GravityField`.

    Raises:
        ValueError: if the header lacks ``earth_gravity_constant``/``radius`` or a data line
            is malformed.
    """
    header: dict[str, str] = {}
    rows = []
    in_head = True
    with open(path, encoding="utf-8", errors="replace") as fh:
        for lineno, line in enumerate(fh, 1):
            parts = line.split()
            if not parts:
                continue
            if in_head:
                if parts[0] == "end_of_head":
                    in_head = False
                elif len(parts) >= 2:
                    header[parts[0].lower()] = parts[1]
                continue
            key = parts[0].lower()
            if key not in ("gfc", "gfct"):
                continue
            try:
                n, m = int(parts[1]), int(parts[2])
                cnm, snm = (float(p.replace("D", "E").replace("d", "e")) for p in parts[3:5])
            except (IndexError, ValueError):
                raise ValueError(f"{path}: line {lineno}: malformed coefficient line "
                                 f"{line.strip()!r}") from None
            rows.append((n, m, cnm, snm))
    if in_head:
        raise ValueError(f"{path}: no `end_of_head` line: not an ICGEM .gfc file")
    try:
        mu = float(header["earth_gravity_constant"].replace("D", "E"))
        radius = float(header["radius"].replace("D", "E"))
    except KeyError as e:
        raise ValueError(f"{path}: header lacks {e.args[0]!r}") from None
    file_nmax = max(n for n, *_ in rows) if rows else 0
    nmax = int(header.get("max_degree", file_nmax)) if max_degree is None else int(max_degree)
    nmax = min(nmax, file_nmax) if max_degree is None else nmax
    c, s = _from_rows(rows, nmax)
    if header.get("norm", "fully_normalized").lower().startswith("un"):
        from math import factorial

        for n in range(nmax + 1):
            for m in range(n + 1):
                k = np.sqrt((2 - (m == 0)) * (2 * n + 1) * factorial(n - m) / factorial(n + m))
                c[n, m] /= k
                s[n, m] /= k
    return GravityField(mu=mu, radius=radius, c=c, s=s,
                        name=header.get("modelname", os.path.basename(str(path))),
                        tide_system=header.get("tide_system", "unknown"))
