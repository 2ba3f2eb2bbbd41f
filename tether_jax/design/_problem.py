"""The design-problem interface and the compiled programs that evaluate a problem.

- :class:`Evaluation`: objective, inequality constraints ``g(x) <= 0`` and success of one
  design.
- :class:`AbstractDesignProblem`: what every design problem declares (its box, the
  evaluation ``x -> Evaluation``, optionally a forward-mode twin and XLA options).
- :func:`evaluate_design`, :func:`evaluate_with_jacobian`: the value program and the
  value-and-Jacobian program, compiled once per problem structure and shared by the
  optimiser, the gradient check and the searches.
"""

import abc

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float

from .._xla import options_jit
from ._box import Box


class Evaluation(eqx.Module):
    """Objective and constraints of one design.

    Attributes:
        objective: the quantity minimised (dimensionless or as documented by the problem).
        constraints: ``g(x)``, shape ``(constraints,)``; feasible where all are ``<= 0``.
        success: every solve behind the evaluation reached its end.
    """

    objective: Float[Array, ""]
    constraints: Float[Array, " constraints"]
    success: Bool[Array, ""]


class AbstractDesignProblem(eqx.Module):
    """A design problem: a design vector ``x`` in a :class:`Box`, an objective and
    inequality constraints ``g(x) <= 0`` (``x -> Evaluation``).

    The tools of :mod:`tether_jax.design` take a problem (:func:`optimise`,
    :func:`check_design_gradient`, :func:`grid_search`, :func:`optimise_with_restarts`,
    :func:`polish`, :func:`design_report`); they also take any plain callable ``x ->
    Evaluation``, which they differentiate by ``jax.jacrev`` and compile with XLA's own
    options. A subclass provides ``box`` (a field or a property) and :meth:`__call__`; it
    may override ``names``, ``compiler_options`` and :meth:`forward_mode`.

    Attributes:
        box: the bounds of the design vector, physical units (abstract); the reports
            optimise in it, :func:`optimise` takes any box inside which the problem is
            defined.
        names: the design variable names, in order; default ``box.names``.
        compiler_options: the XLA options of the programs that evaluate the problem
            (:func:`tether_jax._xla.options_jit`); default ``None``: XLA's own.
    """

    box: eqx.AbstractVar[Box]

    @abc.abstractmethod
    def __call__(self, x: Float[Array, " vars"]) -> Evaluation:
        """The :class:`Evaluation` of design ``x`` (physical units, inside ``box``);
        differentiable and traceable."""

    @property
    def names(self) -> tuple[str, ...]:
        """Design variable names, in order (default ``box.names``)."""
        return self.box.names

    @property
    def compiler_options(self) -> dict | None:
        """XLA options of the programs that evaluate this problem (default ``None``: XLA's
        own)."""
        return None

    def forward_mode(self) -> "AbstractDesignProblem | None":
        """The forward-mode twin: the same problem with a solve that supports ``jax.jvp``,
        which :func:`evaluate_with_jacobian` differentiates with ``jax.jacfwd`` (cheaper
        than ``jax.jacrev`` for a few design variables). Called on a concrete problem,
        outside any trace. Default ``None``: no twin, ``jax.jacrev`` of this problem."""
        return None


_SOLVE_ERRORS = (eqx.EquinoxRuntimeError, jax.errors.JaxRuntimeError)
"""Raised by a value-and-Jacobian call whose solve fails inside the derivative (seen: a
non-finite implicit derivative of a taut/slack event time for some fuel members of the
burn design)."""


def _as_vector(ev: Evaluation) -> Float[Array, " outputs"]:
    return jnp.concatenate([ev.objective[None], ev.constraints])


def objective_and_constraints(problem, x) -> Float[Array, " outputs"]:
    """``(objective, *constraints)`` of ``problem(x)`` as one vector (one solve)."""
    return _as_vector(problem(x))


@options_jit
def evaluate_design(evaluate, x: Float[Array, " vars"]) -> Evaluation:
    """``evaluate(x)``, compiled once per problem structure (``evaluate`` is an Equinox
    module: its arrays are traced)."""
    return evaluate(x)


@options_jit
def _evaluate_batch(evaluate, X):
    return jax.vmap(evaluate)(X)


def evaluate_shape(evaluate, x0) -> int:
    """Number of constraints of ``evaluate`` (from an abstract evaluation, no solve)."""
    out = eqx.filter_eval_shape(evaluate, jnp.asarray(x0, float))
    return int(out.constraints.shape[0])


def evaluate_with_jacobian(evaluate, x: Float[Array, " vars"]):
    """``(evaluate(x), J)`` with ``J = d(objective, *constraints)/dx`` of shape
    ``(1 + constraints, vars)``: one compiled program, shared by the optimiser steps and
    the gradient check (so the check tests what the optimiser uses).

    By ``jax.jacrev``, or by ``jax.jacfwd`` of the forward-mode twin when ``evaluate`` is
    an :class:`AbstractDesignProblem` whose :meth:`~AbstractDesignProblem.forward_mode`
    returns one (taken here, outside the compiled program: the twin is another problem
    structure). With a few design variables forward mode is the cheaper one, to run and to
    compile (the tow design's 4 variables: docs/performance.md, section "Tow design")."""
    twin = evaluate.forward_mode() if isinstance(evaluate, AbstractDesignProblem) else None
    if twin is None:
        return _value_and_jacobian(evaluate, x, False)
    return _value_and_jacobian(twin, x, True)


@options_jit
def _value_and_jacobian(problem, x, forward: bool):
    """``(problem(x), J)`` by ``jax.jacfwd`` (``forward``, static) or ``jax.jacrev``."""

    def f(x):
        ev = problem(x)
        return _as_vector(ev), ev

    jac, ev = (jax.jacfwd if forward else jax.jacrev)(f, has_aux=True)(x)
    return ev, jac
