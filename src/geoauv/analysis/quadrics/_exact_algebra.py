"""Exact linear algebra over a sympy domain (QQ or a real number field QQ<α>).

Matrices are lists of rows of domain elements (:data:`Rows`); every function takes the
domain first, so the same code runs over the rationals and over the number fields
that the exact back end creates when it adjoins square roots.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "Rows",
    "congruence_diagonal",
    "determinant",
    "determinant_3x3",
    "identity_rows",
    "inverse",
    "multiply",
    "null_space",
    "pencil_cubic",
    "restrict_form",
    "row_reduce",
    "transposed",
    "upper_pairs",
]

#: A matrix as a list of rows of domain elements.
Rows = list[list[Any]]


def identity_rows(domain: Any, size: int) -> Rows:
    """The identity matrix of ``size`` over ``domain``.

    Parameters
    ----------
    domain : sympy domain or None
        The number field of the data (QQ or QQ<α>); None in numeric mode.
    size : int
        The number of variables (rows and columns).

    Returns
    -------
    list of rows
        The identity.
    """
    return [[domain.one if i == j else domain.zero for j in range(size)] for i in range(size)]


def transposed(matrix: Rows) -> Rows:
    """The transpose.

    Parameters
    ----------
    matrix : matrix
        A matrix of the back end's arithmetic.

    Returns
    -------
    list of rows
        The transpose.
    """
    return [list(column) for column in zip(*matrix, strict=True)]


def multiply(domain: Any, left: Rows, right: Rows) -> Rows:
    """The product ``left · right`` (skipping zero entries).

    Parameters
    ----------
    domain : sympy domain or None
        The number field of the data (QQ or QQ<α>); None in numeric mode.
    left : matrix
        Left factor.
    right : matrix
        Right factor.

    Returns
    -------
    list of rows
        left · right.
    """
    cols = len(right[0])
    out = []
    for row in left:
        new = [domain.zero] * cols
        for k, entry in enumerate(row):
            if entry:
                right_row = right[k]
                for j in range(cols):
                    other = right_row[j]
                    if other:
                        new[j] = new[j] + entry * other
        out.append(new)
    return out


def restrict_form(domain: Any, form: Rows, subspace: Rows) -> Rows:
    """Sᵀ F S: the form F restricted to the column span of S.

    Parameters
    ----------
    domain : sympy domain or None
        The number field of the data (QQ or QQ<α>); None in numeric mode.
    form : matrix (d, d)
        A symmetric quadratic form.
    subspace : matrix (d, k)
        Columns spanning a subspace.

    Returns
    -------
    list of rows
        Sᵀ F S.
    """
    return multiply(domain, transposed(subspace), multiply(domain, form, subspace))


def row_reduce(domain: Any, matrix: Rows, ncols: int) -> tuple[Rows, list[int]]:
    """Reduced row echelon form (nonzero rows only) and its pivot columns.

    Parameters
    ----------
    domain : sympy domain or None
        The number field of the data (QQ or QQ<α>); None in numeric mode.
    matrix : matrix
        A matrix of the back end's arithmetic.
    ncols : int
        Number of columns.

    Returns
    -------
    tuple (list of rows, list of int)
        The nonzero rows of the reduced echelon form and its pivot columns.
    """
    reduced = [list(row) for row in matrix]
    pivots: list[int] = []
    row = 0
    for col in range(ncols):
        if row == len(reduced):
            break
        pivot = next((i for i in range(row, len(reduced)) if reduced[i][col]), None)
        if pivot is None:
            continue
        reduced[row], reduced[pivot] = reduced[pivot], reduced[row]
        inv = domain.one / reduced[row][col]
        reduced[row] = [x * inv for x in reduced[row]]
        pivot_row = reduced[row]
        for i in range(len(reduced)):
            if i != row and reduced[i][col]:
                factor = reduced[i][col]
                reduced[i] = [a - factor * b if b else a
                              for a, b in zip(reduced[i], pivot_row, strict=True)]
        pivots.append(col)
        row += 1
    return reduced[:row], pivots


def null_space(domain: Any, matrix: Rows, ncols: int) -> Rows | None:
    """Columns spanning {x : M x = 0} as an (ncols, k) matrix, None when k = 0.

    Parameters
    ----------
    domain : sympy domain or None
        The number field of the data (QQ or QQ<α>); None in numeric mode.
    matrix : matrix
        A matrix of the back end's arithmetic.
    ncols : int
        Number of columns.

    Returns
    -------
    list of rows or None
        An (ncols, k) basis of {x : M x = 0}; None when k = 0.
    """
    reduced, pivots = row_reduce(domain, matrix, ncols) if matrix else ([], [])
    free = [c for c in range(ncols) if c not in pivots]
    if not free:
        return None
    out = [[domain.zero] * len(free) for _ in range(ncols)]
    for j, free_col in enumerate(free):
        out[free_col][j] = domain.one
        for i, pivot in enumerate(pivots):
            if reduced[i][free_col]:
                out[pivot][j] = -reduced[i][free_col]
    return out


def inverse(domain: Any, matrix: Rows) -> Rows:
    """The inverse of a square matrix (ZeroDivisionError when it is singular).

    Parameters
    ----------
    domain : sympy domain or None
        The number field of the data (QQ or QQ<α>); None in numeric mode.
    matrix : matrix
        A matrix of the back end's arithmetic.

    Returns
    -------
    list of rows
        The inverse.
    """
    size = len(matrix)
    augmented = [list(row) + unit
                 for row, unit in zip(matrix, identity_rows(domain, size), strict=True)]
    reduced, pivots = row_reduce(domain, augmented, 2 * size)
    if pivots[:size] != list(range(size)):
        raise ZeroDivisionError("singular matrix")
    return [row[size:] for row in reduced]


def determinant(domain: Any, matrix: Rows) -> Any:
    """The determinant (Gaussian elimination).

    Parameters
    ----------
    domain : sympy domain or None
        The number field of the data (QQ or QQ<α>); None in numeric mode.
    matrix : matrix
        A matrix of the back end's arithmetic.

    Returns
    -------
    domain element
        The determinant.
    """
    work = [list(row) for row in matrix]
    size = len(work)
    det = domain.one
    for col in range(size):
        pivot = next((i for i in range(col, size) if work[i][col]), None)
        if pivot is None:
            return domain.zero
        if pivot != col:
            work[col], work[pivot] = work[pivot], work[col]
            det = -det
        det = det * work[col][col]
        inv = domain.one / work[col][col]
        for i in range(col + 1, size):
            if work[i][col]:
                factor = work[i][col] * inv
                work[i] = [a - factor * b for a, b in zip(work[i], work[col], strict=True)]
    return det


def congruence_diagonal(domain: Any, form: Rows) -> tuple[list[Any], Rows]:
    """Congruence diagonalisation: yᵀ F y = Σ_k D[k] (W[k]·y)², rows W[k] independent.

    Returns the diagonal entries D (nonzero, as many as the rank) and the rows W.

    Parameters
    ----------
    domain : sympy domain or None
        The number field of the data (QQ or QQ<α>); None in numeric mode.
    form : matrix (d, d)
        A symmetric quadratic form.

    Returns
    -------
    tuple (list, list of rows)
        The diagonal entries D and the rows W.
    """
    size = len(form)
    work = [list(row) for row in form]
    change = identity_rows(domain, size)
    diagonal: list[Any] = []
    for k in range(size):
        pivot = next((i for i in range(k, size) if work[i][i]), None)
        if pivot is None:
            pair = next(((i, j) for i in range(k, size) for j in range(i + 1, size)
                         if work[i][j]), None)
            if pair is None:
                break
            i, j = pair
            for c in range(size):
                work[i][c] = work[i][c] + work[j][c]
            for r in range(size):
                work[r][i] = work[r][i] + work[r][j]
                change[r][i] = change[r][i] + change[r][j]
            pivot = i
        if pivot != k:
            work[k], work[pivot] = work[pivot], work[k]
            for r in range(size):
                work[r][k], work[r][pivot] = work[r][pivot], work[r][k]
                change[r][k], change[r][pivot] = change[r][pivot], change[r][k]
        head = work[k][k]
        for i in range(k + 1, size):
            if work[i][k]:
                factor = work[i][k] / head
                work[i] = [a - factor * b for a, b in zip(work[i], work[k], strict=True)]
                for r in range(size):
                    work[r][i] = work[r][i] - factor * work[r][k]
                    change[r][i] = change[r][i] - factor * change[r][k]
        diagonal.append(head)
    rows = inverse(domain, change)[: len(diagonal)]
    return diagonal, rows


def upper_pairs(size: int) -> list[tuple[int, int]]:
    """Index pairs (i, j), i ≤ j, of the upper triangle of a size × size matrix.

    Parameters
    ----------
    size : int
        The number of variables (rows and columns).

    Returns
    -------
    list of tuple of int
        The pairs (i, j), i ≤ j.
    """
    return [(i, j) for i in range(size) for j in range(i, size)]


def determinant_3x3(matrix: Any, zero: Any) -> Any:
    """Determinant of a 3×3 matrix of any ring (``zero`` its zero).

    Parameters
    ----------
    matrix : matrix
        A matrix of the back end's arithmetic.
    zero : ring element
        The zero of the entries' ring.

    Returns
    -------
    ring element
        The determinant.
    """
    return (
        zero
        + matrix[0][0] * (matrix[1][1] * matrix[2][2] - matrix[1][2] * matrix[2][1])
        - matrix[0][1] * (matrix[1][0] * matrix[2][2] - matrix[1][2] * matrix[2][0])
        + matrix[0][2] * (matrix[1][0] * matrix[2][1] - matrix[1][1] * matrix[2][0])
    )


def pencil_cubic(first: Any, second: Any, zero: Any) -> list[Any]:
    """Coefficients c0..c3 of det(P + tQ) for 3×3 P = ``first``, Q = ``second``
    (multilinear expansion; any ring, ``zero`` its zero).

    Parameters
    ----------
    first : matrix (d, d)
        First form of the pencil first + t·second.
    second : matrix (d, d)
        Second form of the pencil.
    zero : ring element
        The zero of the entries' ring.

    Returns
    -------
    list of 4 ring elements
        The coefficients c0, c1, c2, c3.
    """
    coefficients = [zero, zero, zero, zero]
    for mask in range(8):
        mixed = [[(second if (mask >> j) & 1 else first)[i][j] for j in range(3)]
                 for i in range(3)]
        degree = bin(mask).count("1")
        coefficients[degree] = coefficients[degree] + determinant_3x3(mixed, zero)
    return coefficients
