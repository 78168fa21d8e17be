"""Converters: each takes (dotted key, raw TOML value) and returns the clean value or
raises :class:`ScenarioError` with a one-line message that starts with the key."""

from __future__ import annotations

import math
import re
from typing import Any, Callable, Iterable

from .config import ScenarioError


Converter = Callable[[str, Any], Any]


def scenario_error(key: str, message: str) -> ScenarioError:
    return ScenarioError(f"{key}: {message}")


def describe(value: Any) -> str:
    """Short one-line description of a raw TOML value, for 'got ...'."""
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, dict):
        return "a table"
    kind = {str: "string", int: "integer", float: "float", list: "array"}.get(type(value))
    text = repr(value)  # repr keeps it on one line (escapes newlines)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{kind or type(value).__name__} {text}"


def number(key: str, value: Any) -> float:
    # bool is a subclass of int, but `radius = true` is a mistake, not 1.0
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise scenario_error(key, f"must be a number, got {describe(value)}")
    try:
        x = float(value)
    except OverflowError:  # an integer beyond the float range
        x = math.inf
    if not math.isfinite(x):
        raise scenario_error(key, f"must be a finite number, got {describe(value)}")
    return x


def integer(key: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise scenario_error(key, f"must be an integer, got {describe(value)}")
    return value


def string(key: str, value: Any) -> str:
    if not isinstance(value, str):
        raise scenario_error(key, f"must be a string, got {describe(value)}")
    return value


def checked(convert: Converter, test: Callable[[Any], bool], requirement: str) -> Converter:
    """``convert``, then refuse values failing ``test`` with 'must <requirement>, got x'."""

    def convert_checked(key: str, value: Any) -> Any:
        x = convert(key, value)
        if not test(x):
            raise scenario_error(key, f"must {requirement}, got {x!r}")
        return x

    return convert_checked


def array_of(*items: Converter, what: str) -> Converter:
    """A fixed-length array whose elements are converted position by position."""

    def convert(key: str, value: Any) -> list:
        if not isinstance(value, list) or len(value) != len(items):
            raise scenario_error(key, f"must be an array {what}, got {describe(value)}")
        return [item(f"{key}[{i}]", x) for i, (item, x) in enumerate(zip(items, value))]

    return convert


def list_of(item: Converter, what: str, min_length: int = 0) -> Converter:
    """An array of any length >= ``min_length`` whose elements all go through ``item``."""

    def convert(key: str, value: Any) -> list:
        if not isinstance(value, list):
            raise scenario_error(key, f"must be an array of {what}, got {describe(value)}")
        if len(value) < min_length:
            raise scenario_error(key, f"must have at least {min_length} element(s), got {len(value)}")
        return [item(f"{key}[{i}]", x) for i, x in enumerate(value)]

    return convert


POSITIVE = checked(number, lambda x: x > 0, "be > 0")
NONNEGATIVE = checked(number, lambda x: x >= 0, "be >= 0")
POSITIVE_INT = checked(integer, lambda n: n > 0, "be a positive integer")
# Lengths and coordinates stay within 1e100 (lengths above 1e-100), so that squares and
# products of three of them are normal floats: the shapes and the grids square them
# (semi_axes = [1e308, 1] overflowed, [5e-301, 1e-300] divided by zero).
LENGTH = checked(POSITIVE, lambda x: 1e-100 <= x <= 1e100, "be in [1e-100, 1e100]")
COORDINATE = checked(number, lambda x: abs(x) <= 1e100, "be in [-1e100, 1e100]")
# The model's parameters likewise: Q = 1e200 squared the right-hand side's norm past the
# float range and the pressure solve failed with a NaN residual, naming no key.
PARAMETER = checked(POSITIVE, lambda x: 1e-100 <= x <= 1e100, "be in [1e-100, 1e100]")
COEFFICIENT = checked(NONNEGATIVE, lambda x: x <= 1e100, "be in [0, 1e100]")
POINT = array_of(COORDINATE, COORDINATE, what="[x, y] of two numbers")
SEMI_AXES = array_of(LENGTH, LENGTH, what="[a, b] of two positive numbers")
POINT_3D = array_of(COORDINATE, COORDINATE, COORDINATE, what="[x, y, z] of three numbers")
SEMI_AXES_3D = array_of(LENGTH, LENGTH, LENGTH, what="[a, b, c] of three positive numbers")
NAME_RE = re.compile(r"[A-Za-z0-9._-]+")
SINGLE_LINE = checked(string, lambda s: "\n" not in s and "\r" not in s, "be a single line")


def one_of(choices: Iterable[str]) -> Converter:
    choices = tuple(choices)
    return checked(string, lambda s: s in choices, "be one of " + ", ".join(map(repr, choices)))
