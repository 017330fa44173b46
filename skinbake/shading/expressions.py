"""A tiny expression language shared by Python, GLSL and HLSL.

The mapping from shading inputs to LUT coordinates is written once, as text in
the common subset of the three languages: arithmetic (``+ - * /``), unary
minus, parentheses, float literals, names, and calls of ``clamp(x, lo, hi)``.
Python evaluates it with numpy (:func:`evaluate`); the shader generator pastes
the same text into GLSL and HLSL functions. A test re-reads the *generated*
shader files, extracts the expressions and evaluates them here, so the preview
renderer and the shaders cannot drift apart silently.

Only the listed syntax is accepted (checked on the parsed tree); anything
else is a :class:`~skinbake.errors.ParameterError`, so evaluating a string can
never run arbitrary code.
"""

from __future__ import annotations

import ast
from collections.abc import Mapping
from typing import Any

import numpy as np

from skinbake.errors import ParameterError

_BINOPS = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide}


def _clamp(x: Any, lo: Any, hi: Any) -> np.ndarray:
    """GLSL/HLSL ``clamp``: ``min(max(x, lo), hi)``."""
    return np.minimum(np.maximum(x, lo), hi)


_FUNCTIONS = {"clamp": _clamp}


def _eval(node: ast.AST, names: Mapping[str, Any], source: str) -> Any:
    if isinstance(node, ast.Expression):
        return _eval(node.body, names, source)
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return float(node.value)
    if isinstance(node, ast.Name):
        if node.id not in names:
            raise ParameterError(f"expression {source!r}: unknown name {node.id!r}; known: {', '.join(sorted(names))}")
        return names[node.id]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        value = _eval(node.operand, names, source)
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        return _BINOPS[type(node.op)](_eval(node.left, names, source), _eval(node.right, names, source))
    if (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id in _FUNCTIONS
        and not node.keywords
    ):
        return _FUNCTIONS[node.func.id](*(_eval(a, names, source) for a in node.args))
    raise ParameterError(
        f"expression {source!r}: unsupported syntax {type(node).__name__}; "
        "allowed: numbers, names, + - * /, unary minus, clamp(x, lo, hi)"
    )


def evaluate(expression: str, names: Mapping[str, Any]) -> Any:
    """Evaluate ``expression`` (the shared subset) with numpy values for ``names``.

    A trailing ``f`` on float literals (``0.5f``, HLSL style) is not part of
    the subset; write ``0.5``.
    """
    try:
        tree = ast.parse(expression.strip(), mode="eval")
    except SyntaxError as exc:
        raise ParameterError(f"expression {expression!r} is not valid: {exc.msg}") from None
    with np.errstate(divide="ignore", invalid="ignore"):
        return _eval(tree, names, expression)
