"""Symbolic derivation pipeline: a JAX Lagrangian in, lean JAX source code out.

The equations of motion of a model are defined once, as a JAX Lagrangian (and optional
non-potential force). :mod:`tether_jax.mechanics` differentiates that definition by
autodiff at every call; this module derives the *same* equations once, symbolically, and
emits them as plain scalar ``jax.numpy`` code, which XLA evaluates with a fraction of the
operations (no Hessians of ``L`` at run time, common subexpressions computed once,
sines and cosines of sums expanded into those of the coordinates):

1. :func:`to_sympy` traces a JAX function with :func:`jax.make_jaxpr` and interprets the
   jaxpr with SymPy (NumPy object arrays of SymPy expressions), the parameters as
   symbols, so no equation is retyped;
2. :func:`lagrange_equations` forms ``M = d^2L/dqd^2`` and
   ``f = dL/dq - (d^2L/dqd dq) qd + Q`` (``M qdd = f``) and :func:`constraint_force` the
   force that holds one coordinate fixed (the tether tension of the tow);
3. :func:`ldl_solve` solves ``M x = f`` by an unrolled ``LDL^T`` factorisation in
   symbols;
4. :func:`emit_function` writes a Python function of scalars, after
   :func:`expand_trig_sums` and common-subexpression elimination (:func:`sympy.cse`).

The generated code is checked in (e.g. :mod:`tether_jax.tow.planar._lean`) with a test that
regenerates it and compares, and a test that holds it to the autodiff reference at
random states. SymPy is needed only to (re)generate, never to run.
"""

import re
from collections.abc import Callable, Sequence
from fractions import Fraction

import jax
import numpy as np

try:  # optional: only generation needs SymPy
    import sympy as sp
    from sympy.codegen.cfunctions import expm1, log1p
except ImportError:  # pragma: no cover
    sp = None


def _require_sympy():
    if sp is None:  # pragma: no cover
        raise ImportError("tether_jax.mechanics.derive needs SymPy: pip install sympy")


def _number(v) -> "sp.Expr":
    """A Python/NumPy number as an exact SymPy number when it is a short binary fraction."""
    v = float(v)
    fr = Fraction(v)
    if fr.denominator <= 1024 and abs(fr.numerator) < 2**53:
        return sp.Rational(fr.numerator, fr.denominator)
    return sp.Float(v, 17)


def _sym_array(x) -> np.ndarray:
    """``x`` (numeric or symbolic) as a NumPy object array of SymPy expressions."""
    a = np.asarray(x)
    if a.dtype == object:
        return a
    out = np.empty(a.shape, dtype=object)
    for idx in np.ndindex(a.shape):
        out[idx] = _number(a[idx])
    return out


def _vec(f):
    return np.frompyfunc(f, 1, 1)


_UNARY = {
    "sin": _vec(lambda x: sp.sin(x)),
    "cos": _vec(lambda x: sp.cos(x)),
    "sqrt": _vec(lambda x: sp.sqrt(x)),
    "rsqrt": _vec(lambda x: 1 / sp.sqrt(x)),
    "exp": _vec(lambda x: sp.exp(x)),
    "log": _vec(lambda x: sp.log(x)),
    "expm1": _vec(lambda x: expm1(x)),
    "log1p": _vec(lambda x: log1p(x)),
    "neg": _vec(lambda x: -x),
    "square": _vec(lambda x: x**2),
    "tan": _vec(lambda x: sp.tan(x)),
}
_BINARY = {
    "add": lambda a, b: a + b,
    "add_any": lambda a, b: a + b,
    "sub": lambda a, b: a - b,
    "mul": lambda a, b: a * b,
    "div": lambda a, b: a / b,
    "pow": lambda a, b: a**b,
}
# Structural primitives, linear in their floating-point inputs: interpreted by their
# (numerically computed, 0/1) Jacobian, so every indexing/reshaping primitive works.
_LINEAR = {
    "broadcast_in_dim", "reshape", "squeeze", "expand_dims", "slice", "concatenate",
    "stack", "unstack", "pad", "transpose", "scatter-add", "gather", "dynamic_slice",
    "dynamic_update_slice", "copy", "copy_p", "reduce_sum", "rev", "select_n",
    "convert_element_type", "reduce_precision", "split",
}
_CALLS = {"pjit", "jit", "closed_call", "core_call", "remat", "checkpoint"}


def _is_symbolic(a) -> bool:
    return isinstance(a, np.ndarray) and a.dtype == object


def _linear_apply(eqn, vals):
    """Apply a structural primitive by its Jacobian w.r.t. the floating-point inputs."""
    lin = [i for i, var in enumerate(eqn.invars) if np.issubdtype(var.aval.dtype, np.floating)]
    if any(not np.issubdtype(eqn.invars[i].aval.dtype, np.floating) and _is_symbolic(vals[i])
           for i in range(len(vals))):
        raise NotImplementedError(f"{eqn.primitive.name}: symbolic integer/boolean operand")
    base = [np.zeros(var.aval.shape, var.aval.dtype) if i in lin else np.asarray(vals[i])
            for i, var in enumerate(eqn.invars)]

    def run(args):
        out = eqn.primitive.bind(*args, **eqn.params)
        return [np.asarray(o) for o in (out if eqn.primitive.multiple_results else [out])]

    outs = [np.zeros(o.aval.shape, dtype=object) for o in eqn.outvars]
    for o in outs:
        o.fill(sp.Integer(0))
    for i in lin:
        x = _sym_array(vals[i])
        for idx in np.ndindex(x.shape):
            args = list(base)
            e = np.zeros(x.shape, eqn.invars[i].aval.dtype)
            e[idx] = 1.0
            args[i] = e
            for o, col in zip(outs, run(args)):
                for oidx in np.ndindex(col.shape):
                    c = col[oidx]
                    if c == 0:
                        continue
                    o[oidx] = o[oidx] + (x[idx] if c == 1 else _number(c) * x[idx])
    return outs


def _dot_general(eqn, a, b):
    (lc, rc), (lb, rb) = eqn.params["dimension_numbers"]
    a, b = _sym_array(a), _sym_array(b)
    if not lb:
        return np.asarray(np.tensordot(a, b, axes=(lc, rc)), dtype=object)
    # batch dimensions first (dot_general's output layout: batch, lhs free, rhs free)
    a = np.moveaxis(a, lb, range(len(lb)))
    b = np.moveaxis(b, rb, range(len(rb)))
    lc = [len(lb) + sorted(set(range(a.ndim)) - set(lb)).index(d) for d in lc]
    rc = [len(rb) + sorted(set(range(b.ndim)) - set(rb)).index(d) for d in rc]
    nb = len(lb)
    out = None
    for idx in np.ndindex(a.shape[:nb]):
        axes = ([d - nb for d in lc], [d - nb for d in rc])
        r = np.asarray(np.tensordot(a[idx], b[idx], axes=axes), dtype=object)
        if out is None:
            out = np.empty(a.shape[:nb] + r.shape, dtype=object)
        out[idx] = r
    return out


def _eval_jaxpr(jaxpr, consts, args):
    env = {}

    def read(v):
        if isinstance(v, jax.extend.core.Literal):
            return np.asarray(v.val)
        return env[v]

    for v, c in zip(jaxpr.constvars, consts):
        env[v] = np.asarray(c)
    for v, a in zip(jaxpr.invars, args):
        env[v] = a
    for eqn in jaxpr.eqns:
        vals = [read(v) for v in eqn.invars]
        name = eqn.primitive.name
        if not any(_is_symbolic(v) for v in vals):  # constant folding
            out = eqn.primitive.bind(*vals, **eqn.params)
            outs = [np.asarray(o) for o in (out if eqn.primitive.multiple_results else [out])]
        elif name in _CALLS or ("jaxpr" in eqn.params and name not in _LINEAR):
            inner = eqn.params.get("jaxpr", eqn.params.get("call_jaxpr"))
            outs = _eval_jaxpr(inner.jaxpr, inner.consts, vals)
        elif name in ("custom_jvp_call", "custom_vjp_call"):
            inner = eqn.params["call_jaxpr"]
            outs = _eval_jaxpr(inner.jaxpr, inner.consts, vals)
        elif name in _UNARY:
            outs = [np.asarray(_UNARY[name](_sym_array(vals[0])), dtype=object)]
        elif name in _BINARY:
            outs = [np.asarray(_BINARY[name](_sym_array(vals[0]), _sym_array(vals[1])),
                               dtype=object)]
        elif name == "integer_pow":
            y = eqn.params["y"]
            outs = [np.asarray(_vec(lambda x: x**y)(_sym_array(vals[0])), dtype=object)]
        elif name == "dot_general":
            outs = [_dot_general(eqn, *vals)]
        elif name in _LINEAR:
            outs = _linear_apply(eqn, vals)
        else:
            raise NotImplementedError(f"to_sympy: primitive {name!r} is not supported")
        for v, o in zip(eqn.outvars, outs):
            env[v] = np.asarray(o, dtype=o.dtype if isinstance(o, np.ndarray) else object)
    return [read(v) for v in jaxpr.outvars]


def to_sympy(fn: Callable, *args: np.ndarray) -> list[np.ndarray]:
    """Evaluate the JAX function ``fn`` on SymPy inputs by interpreting its jaxpr.

    Args:
        fn: a function of arrays (traced once with :func:`jax.make_jaxpr`).
        *args: NumPy object arrays of SymPy expressions (symbols), one per argument of
            ``fn``, with the argument's shape.

    Returns:
        the outputs of ``fn`` (flattened pytree), as NumPy object arrays of SymPy
        expressions (numeric outputs that do not depend on the inputs as SymPy numbers).
    """
    _require_sympy()
    specs = [jax.ShapeDtypeStruct(np.shape(a), np.float64) for a in args]
    closed = jax.make_jaxpr(fn)(*specs)
    outs = _eval_jaxpr(closed.jaxpr, closed.consts, [_sym_array(a) for a in args])
    return [_sym_array(o) for o in outs]


def lagrange_equations(L, q: Sequence, qd: Sequence, Q: Sequence | None = None):
    """Mass matrix ``M`` and right-hand side ``f`` of ``M qdd = f`` (SymPy).

    ``M_ij = d^2 L / dqd_i dqd_j``, ``f_i = dL/dq_i - sum_j (d^2 L / dqd_i dq_j) qd_j + Q_i``.
    """
    n = len(q)
    Q = [0] * n if Q is None else Q
    p = [sp.diff(L, v) for v in qd]
    M = [[sp.diff(p[i], qd[j]) for j in range(n)] for i in range(n)]
    f = [sp.diff(L, q[i]) - sum(sp.diff(p[i], q[j]) * qd[j] for j in range(n)) + Q[i]
         for i in range(n)]
    return M, f


def constraint_force(L, Q_k, q: Sequence, qd: Sequence, qdd: Sequence, k_q, k_qd):
    """Force ``d/dt dL/dqd_k - dL/dq_k - Q_k`` along a motion that keeps ``q_k`` fixed.

    ``q, qd, qdd``: the free coordinates, rates and accelerations (symbols); ``k_q``,
    ``k_qd``: the fixed coordinate and its rate (set to zero by the caller afterwards).
    """
    pk = sp.diff(L, k_qd)
    dpk = sum(sp.diff(pk, a) * b for a, b in zip(q, qd)) + sum(
        sp.diff(pk, a) * b for a, b in zip(qd, qdd)
    )
    return dpk - sp.diff(L, k_q) - Q_k


def ldl_solve(M, b):
    """``x`` with ``M x = b`` by unrolled ``LDL^T`` (``M`` symmetric positive definite).

    Returns ``(steps, x)``: ``steps`` a list of ``(symbol, expression)`` assignments that
    compute the factors in order, ``x`` the solution in terms of them.
    """
    n = len(b)
    steps, D, Lf = [], [None] * n, [[None] * n for _ in range(n)]

    def new(name, expr):
        s = sp.Symbol(name)
        steps.append((s, expr))
        return s

    for j in range(n):
        D[j] = new(f"_d{j}", M[j][j] - sum(Lf[j][k] ** 2 * D[k] for k in range(j)))
        inv = new(f"_di{j}", 1 / D[j])
        for i in range(j + 1, n):
            Lf[i][j] = new(
                f"_l{i}{j}", (M[i][j] - sum(Lf[i][k] * Lf[j][k] * D[k] for k in range(j))) * inv
            )
    z = [None] * n
    for i in range(n):
        z[i] = new(f"_z{i}", b[i] - sum(Lf[i][k] * z[k] for k in range(i)))
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = new(f"_x{i}", z[i] * sp.Symbol(f"_di{i}") - sum(Lf[k][i] * x[k]
                                                                for k in range(i + 1, n)))
    return steps, x


def expand_trig_sums(expr):
    """Replace ``sin``/``cos`` of sums by products of ``sin``/``cos`` of the terms."""
    return expr.replace(
        lambda e: isinstance(e, (sp.sin, sp.cos)) and e.args[0].is_Add,
        lambda e: sp.expand_trig(e),
    )


def _pow(base: str, e) -> str:
    if e.is_Integer:
        k = int(e)
        if k == -1:
            return f"(1 / {base})"
        return f"{base}**{k}" if k > 0 else f"(1 / {base}**{-k})"
    if e.is_Rational and e.q == 2:
        k = int(e.p)
        s = f"jnp.sqrt({base})"
        if k == 1:
            return s
        if k == -1:
            return f"(1 / {s})"
        return f"{s}**{k}" if k > 0 else f"(1 / {s}**{-k})"
    raise NotImplementedError(f"power {e}")


def _printer():
    from sympy.printing.pycode import PythonCodePrinter

    class Printer(PythonCodePrinter):
        def _print_Pow(self, expr, rational=False):
            b = self.parenthesize(expr.base, sp.printing.precedence.PRECEDENCE["Atom"])
            return _pow(b, expr.exp)

        def _fn(self, name, expr):
            return f"jnp.{name}({self._print(expr.args[0])})"

        def _print_sin(self, e):
            return self._fn("sin", e)

        def _print_cos(self, e):
            return self._fn("cos", e)

        def _print_exp(self, e):
            return self._fn("exp", e)

        def _print_log(self, e):
            return self._fn("log", e)

        def _print_expm1(self, e):
            return self._fn("expm1", e)

        def _print_log1p(self, e):
            return self._fn("log1p", e)

        def _print_Rational(self, e):
            return f"{e.p}/{e.q}" if e.q != 1 else str(e.p)

        def _print_Float(self, e):
            return repr(float(e))

    return Printer({"standard": "python3"})


def emit_function(
    name: str,
    args: Sequence[tuple[str, Sequence, bool]],
    doc: str,
    block: Sequence[tuple],
    steps: Sequence[tuple] = (),
    outputs: Sequence = (),
    mark_shared: int | None = None,
) -> tuple[str, dict[str, int]]:
    """Python source of a function of ``jax.numpy`` scalars that returns a tuple.

    Args:
        name: function name.
        args: ``(argument, symbols, by_attribute)``: the argument is unpacked into its
            symbols, as a sequence of scalars or (``by_attribute``) as the attributes named
            like the symbols (e.g. a parameter object).
        doc: docstring.
        block: ``(symbol, expression)`` pairs computed jointly after common-subexpression
            elimination (:func:`sympy.cse`) and trigonometric expansion
            (:func:`expand_trig_sums`).
        steps: ``(symbol, expression)`` assignments evaluated after the block, in order
            (e.g. :func:`ldl_solve`'s factorisation).
        outputs: expressions (of the symbols above) returned as a tuple.
        mark_shared: when given, the function takes a last argument ``mark`` (default
            ``None``: the identity), applied to the sines and cosines, to the block's
            results and to every common subexpression that the code uses at least
            ``mark_shared`` times: the hook for a fusion barrier (XLA on CPU recomputes
            the shared work of a vmapped field once per output otherwise; see
            :func:`tether_jax.tow.simulate`). The formulas are unchanged.

    Returns:
        ``(source, counts)``: ``counts["ops"]`` the arithmetic operations of the emitted
        code (SymPy's :func:`~sympy.count_ops`), ``counts["sin_cos"]`` its sines and cosines.
    """
    pr = _printer()
    names = [a for a, _, _ in args] + ([] if mark_shared is None else ["mark=None"])
    lines = [f"def {name}({', '.join(names)}):", f'    """{doc}"""']
    for a, syms, by_attr in args:
        if by_attr:
            lines += [f"    {s} = {a}.{s}" for s in syms]
        else:
            lines.append(f"    {', '.join(str(s) for s in syms)}, = {a}")
    exprs = [expand_trig_sums(sp.sympify(e)) for _, e in block]
    reps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("_c"), optimizations="basic")
    assigned = [*reps, *zip((s for s, _ in block), reduced), *steps]
    printed = [(s, pr.doprint(e)) for s, e in assigned]
    marked = set()
    if mark_shared is not None:
        lines.append("    mark = (lambda x: x) if mark is None else mark")
        text = "\n".join(c for _, c in printed) + "\n" + "\n".join(pr.doprint(e) for e in outputs)
        uses = {}
        for tok in re.findall(r"\b_c\d+\b", text):
            uses[tok] = uses.get(tok, 0) + 1
        marked = {str(s) for s, _ in block}
        marked |= {str(s) for s, c in printed[: len(reps)]
                   if "jnp.sin(" in c or "jnp.cos(" in c or uses.get(str(s), 0) >= mark_shared}
    ops = 0
    for (s, e), (_, c) in zip(assigned, printed):
        lines.append(f"    {s} = mark({c})" if str(s) in marked else f"    {s} = {c}")
        ops += sp.count_ops(e)
    outs = [pr.doprint(e) for e in outputs]
    ops += sum(sp.count_ops(e) for e in outputs)
    lines.append(f"    return ({', '.join(outs)},)")
    src = "\n".join(lines) + "\n"
    trig = src.count("jnp.sin(") + src.count("jnp.cos(")
    return src, {"ops": int(ops), "sin_cos": trig}


def module_source(
    header: str, variants: Sequence[tuple[str, Callable[[], tuple[str, dict]]]]
) -> str:
    """The text of a generated module: ``header``, then each variant's functions, then
    ``COUNTS`` (variant name -> the operation counts of :func:`emit_function`).

    Args:
        header: the module's docstring and imports, as it starts the file.
        variants: ``(name, make)`` pairs; ``make()`` returns ``(source, counts)``.
    """
    _require_sympy()
    parts, counts = [], {}
    for key, make in variants:
        src, counts[key] = make()
        parts.append(src)
    return header + "\n\n".join(parts) + f"\n\nCOUNTS = {counts!r}\n"
