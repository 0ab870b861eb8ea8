"""Forward-mode derivatives carried on a leading axis ("jets"), for IDVD's Jacobian.

A jet is an array whose row 0 is a value and whose rows 1..P are the derivatives of that
value with respect to P parameters. Linear operations (sums, differences along an axis,
scaling by constants, matrix products on the trailing axes) act on jets as they stand;
the helpers here are the product rule and the chain rule for elementwise functions.
All jets in one computation have the same number of rows; a jet of one row is a plain
value, so the same code computes values alone when no derivatives are asked for.
"""

from __future__ import annotations

import numpy as np


def mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a * b by the product rule: (ab)' = a' b + a b'."""
    out = a * b[:1]
    out[1:] += a[:1] * b[1:]
    return out


def inv(a: np.ndarray) -> np.ndarray:
    """1 / a: (1/a)' = -a' / a^2."""
    v = 1.0 / a[:1]
    out = a * (-v * v)
    out[:1] = v
    return out


def chain(a: np.ndarray, value: np.ndarray, slope: np.ndarray) -> np.ndarray:
    """f(a) given f(a0) = `value` and f'(a0) = `slope` (both of the shape of a[:1])."""
    out = a * slope
    out[:1] = value
    return out


def affine(a: np.ndarray, scale, offset) -> np.ndarray:
    """scale * a + offset, the offset (a constant) added to the value row only."""
    out = a * scale
    out[:1] += offset
    return out


def sqrt(a: np.ndarray) -> np.ndarray:
    """sqrt(a) of a >= 0; the derivative at a0 = 0 is taken as 0."""
    v = np.sqrt(a[:1])
    return chain(a, v, np.divide(0.5, v, out=np.zeros_like(v), where=v > 0.0))


def relu(a: np.ndarray) -> np.ndarray:
    """max(0, a); the derivative at the kink a0 = 0 is taken as 0."""
    return a * (a[:1] > 0.0)


def absolute(a: np.ndarray) -> np.ndarray:
    """|a|; the derivative at a0 = 0 is taken as 0."""
    return a * np.sign(a[:1])


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sum over the last axis of a * b (a dot product of vectors on the last axis)."""
    return mul(a, b).sum(axis=-1)


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a_x b_y - a_y b_x of planar vectors on the last axis."""
    return mul(a[..., 0], b[..., 1]) - mul(a[..., 1], b[..., 0])
