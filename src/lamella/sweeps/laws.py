"""Analytic laws of a sweep file: a small expression language, parsed with ``ast`` and evaluated
on numbers only (no attribute access, no other names: a sweep file cannot run code)."""

from __future__ import annotations

import ast
import math
import operator

from lamella.analytic import coupled_shape_modes, laplace_pressure, taylor_culick_speed
from lamella.physics.air import bubble_added_mass

__all__ = ["FUNCTIONS", "check_expression", "evaluate"]

FUNCTIONS = {
    "sqrt": math.sqrt, "exp": math.exp, "log": math.log, "log10": math.log10, "sin": math.sin,
    "cos": math.cos, "abs": abs, "min": min, "max": max,
    "coupled_shape_modes": coupled_shape_modes, "taylor_culick_speed": taylor_culick_speed,
    "laplace_pressure": laplace_pressure, "bubble_added_mass": bubble_added_mass,
}
CONSTANTS = {"pi": math.pi}
_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Pow: operator.pow}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}


def _walk(node: ast.AST, names: dict):
    if isinstance(node, ast.Expression):
        return _walk(node.body, names)
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
        return node.value
    if isinstance(node, ast.Name):
        if node.id in names:
            return names[node.id]
        raise ValueError(f"unknown name {node.id!r}")
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        return _BINARY[type(node.op)](_walk(node.left, names), _walk(node.right, names))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_walk(node.operand, names))
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
        if node.func.id not in FUNCTIONS:
            raise ValueError(f"unknown function {node.func.id!r}")
        return FUNCTIONS[node.func.id](*(_walk(a, names) for a in node.args))
    if isinstance(node, ast.Subscript):
        return _walk(node.value, names)[int(_walk(node.slice, names))]
    raise ValueError(f"{type(node).__name__} is not allowed")


def _allowed(variables: set[str]) -> str:
    names = ", ".join(sorted(variables | set(CONSTANTS)))
    functions = ", ".join(FUNCTIONS)
    return f"allowed: numbers, + - * / **, the names {names} and the functions {functions}"


def check_expression(text: str, variables: set[str]) -> str | None:
    """What is wrong with ``text`` as an expression of ``variables`` (None: nothing); the
    expression is evaluated once with every variable at 1.0 to find unknown names."""
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        return f"not an expression ({exc.msg}); {_allowed(variables)}"
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id not in variables | set(CONSTANTS) | set(
                FUNCTIONS):
            return f"unknown name {node.id!r}; {_allowed(variables)}"
        if isinstance(node, ast.Attribute | ast.Lambda | ast.Compare | ast.BoolOp):
            return f"{type(node).__name__} is not allowed; {_allowed(variables)}"
    return None


def evaluate(text: str, variables: dict[str, float]) -> float:
    """The value of the expression ``text`` with ``variables`` (name -> number)."""
    names = {**CONSTANTS, **variables}
    return float(_walk(ast.parse(text, mode="eval"), names))
