"""The closed-loop characteristic polynomial of any law of the registry on
the linear model (8)-(10) (normally the general one: full inertia tensor,
gravity gradient, any pivot angle): the law's rows handed to the model's
one bordered determinant (:func:`derive.model.closed_loop.charpoly_coefficients`,
whose docstring gives the construction); the bundled laws' polynomials,
(31), (41), the combined and the tilt loop's, are the same determinant.
"""
from derive.model import closed_loop


def charpoly_coefficients(law, lin, ideal=True):
    """Coefficients (descending powers of ``s``) of the characteristic
    polynomial of ``law`` (a :class:`derive.model.registry.Law`) closed around the
    linear model ``lin`` (:class:`derive.model.linearize.LinearModel`, the
    general one or any special case): the model's one bordered determinant
    (:func:`derive.model.closed_loop.charpoly_coefficients`) of the law's
    rows (:meth:`derive.model.registry.Law.rows`, ``ideal``: at ``tau_d = 0``).

    Raises
    ------
    ValueError
        When the polynomial is identically zero (a law that cancels the plant).
    """
    rows = {d: ({m: v for m, v in row.items() if m in closed_loop.ANGLES}, den)
            for d, (row, den) in law.rows(ideal).items()}
    try:
        return closed_loop.charpoly_coefficients(rows, lin)
    except ValueError as e:
        raise ValueError(f"law {law.name}: {e}") from None
