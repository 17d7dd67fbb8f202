"""Small dense algebra for the pair passes."""
from numba import njit


@njit(cache=True, inline="always")
def symmetric_cofactors(a, b, c, d, e, g):
    """Cofactors (c00, c11, c22, c01, c02, c12) and determinant of the symmetric
    [[a, d, e], [d, b, g], [e, g, c]]: its inverse is the cofactors over the determinant."""
    c00 = b * c - g * g
    c11 = a * c - e * e
    c22 = a * b - d * d
    c01 = e * g - d * c
    c02 = d * g - b * e
    c12 = d * e - a * g
    return c00, c11, c22, c01, c02, c12, a * c00 + d * c01 + e * c02
