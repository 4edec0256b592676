"""Golden comparisons: a JSON document equal to a recorded one up to the last bits of its floats.

Numerical libraries choose their SIMD and BLAS kernels by CPU, so a float's last bits are not
a property of the program. Floats are compared to a relative tolerance, with an absolute floor
for values that should be 0; everything else (ints, strings, bools, None, keys, list lengths)
exactly.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

# Relative tolerance for a float: replaying logs/circle.mcap here against its recorded metrics,
# and again with numpy's newest SIMD kernels disabled and OpenBLAS on an older core type, the
# floats of metrics.json differed by 6.5e-13 relative at most (drawing.pen.max_penetration_mm).
REL_TOL = 1e-9
# Absolute floor, for values whose truth is 0: the scripted circle's demo_closure is 4.6e-16 on
# one code path and 4.2e-16 on the other. Every metric is in m, mm, deg, N or a fraction; 1e-12
# of any of them is far below what a run can measure.
ABS_TOL = 1e-12


def _kind(value: Any) -> str:
    if isinstance(value, bool):  # before int: True is an int in Python, not here
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "float"
    if isinstance(value, dict):
        return "dict"
    if isinstance(value, (list, tuple)):
        return "list"
    return type(value).__name__


def _floats_match(a: float, b: float, rel: float, abs_: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return math.isclose(a, b, rel_tol=rel, abs_tol=abs_)


def differences(actual: Any, expected: Any, path: str = "", *, rel: float = REL_TOL,
                abs_: float = ABS_TOL) -> Iterator[str]:
    """Every place where ``actual`` differs from ``expected``, and how, in document order."""
    here = path or "(top)"
    ka, ke = _kind(actual), _kind(expected)
    if ka != ke:
        yield f"{here}: {ka} {actual!r} where {ke} {expected!r} was expected"
    elif ka == "dict":
        yield from (f"{here}: key {k!r} missing" for k in expected if k not in actual)
        yield from (f"{here}: unexpected key {k!r}" for k in actual if k not in expected)
        for k in expected:
            if k in actual:
                yield from differences(actual[k], expected[k],
                                       f"{path}.{k}" if path else str(k), rel=rel, abs_=abs_)
    elif ka == "list":
        if len(actual) != len(expected):
            yield f"{here}: {len(actual)} items where {len(expected)} were expected"
        else:
            for i, (a, e) in enumerate(zip(actual, expected, strict=True)):
                yield from differences(a, e, f"{path}[{i}]", rel=rel, abs_=abs_)
    elif ka == "float":
        if not _floats_match(actual, expected, rel, abs_):
            yield (f"{here}: {actual!r} != {expected!r} (relative tolerance {rel:g}, absolute "
                   f"{abs_:g})")
    elif actual != expected:
        yield f"{here}: {actual!r} != {expected!r}"


def first_difference(actual: Any, expected: Any, path: str = "", *, rel: float = REL_TOL,
                     abs_: float = ABS_TOL) -> str | None:
    """Where ``actual`` first differs from ``expected`` and how, or None when they match."""
    return next(differences(actual, expected, path, rel=rel, abs_=abs_), None)


def assert_matches(actual: Any, expected: Any, *, rel: float = REL_TOL,
                   abs_: float = ABS_TOL) -> None:
    """Fail, naming the path of the first difference, unless ``actual`` matches ``expected``."""
    found = first_difference(actual, expected, rel=rel, abs_=abs_)
    if found:
        raise AssertionError(f"differs from the golden value at {found}")
