"""The project's error types: the one place that says what a user error is.

Every problem a user can cause (a bad file, option, value or output path)
and every computation that cannot be carried out for the given numbers
raises a subclass of :class:`ToolkitError`. The command line
(:func:`derive.analysis.cli.run`) turns exactly these into one line
``error: ...`` and exit status 2; anything else is a bug in the toolkit and
keeps its traceback.

The input errors are also ``ValueError`` so that code written against the
earlier API (``except ValueError``) keeps working.

:class:`ErrorCode` is the other side of the same idea in the emitted C: the
codes a generated function returns, defined once (the validity table names
its rules' codes with it, the C backend writes it into the header).
"""
from enum import IntEnum


class ToolkitError(Exception):
    """Base of every error the toolkit reports to its user as one line."""


class InputError(ToolkitError, ValueError):
    """A bad input value: the message names the input and, where there is
    one, the accepted range."""


class ConfigError(InputError):
    """A bad spacecraft description; the message names the file and field."""


class OutputError(ToolkitError, OSError):
    """An output cannot be written (an existing file where a folder is
    wanted, an unwritable folder, a full disk); the message names the path."""


class NumericalError(ToolkitError, ArithmeticError):
    """A computation that cannot be completed for the given numbers (a
    simulation that does not converge, a root isolation that fails); the
    message says which and for what input."""


class ErrorCode(IntEnum):
    """The error codes of the emitted C API, defined once: name, value and
    meaning (the C backend writes them into ``bias_momentum.h``; the validity
    table of :mod:`derive.model.validity` names its rules' codes with them).

    The names and values are a fixed contract of the C library.
    """

    def __new__(cls, value, meaning):
        member = int.__new__(cls, value)
        member._value_ = value
        member.meaning = meaning
        return member

    BM_OK = 0, "success"
    BM_ERR_NULL = -1, "a pointer argument is NULL"
    BM_ERR_NONFINITE = -2, "an input is NaN or infinite"
    BM_ERR_INERTIA = -3, ("inertia not positive definite, or principal moments break "
                          "the triangle inequality")
    BM_ERR_SINGULAR = -4, "Euler-angle kinematic singularity, |cos(phi)| < BM_COS_PHI_MIN"
    BM_ERR_OVERFLOW = -5, "a result is not finite (overflow): inputs out of range"
    BM_ERR_PARAM = -6, "an invalid controller parameter"
    BM_ERR_RANGE = -7, "an input outside its documented range (the BM_*_MIN/MAX bounds)"
