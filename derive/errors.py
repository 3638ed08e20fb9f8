"""The project's error types: the one place that says what a user error is.

Every problem a user can cause (a bad file, option, value or output path)
and every computation that cannot be carried out for the given numbers
raises a subclass of :class:`ToolkitError`. The command line
(:func:`derive.analysis.cli.run`) turns exactly these into one line
``error: ...`` and exit status 2; anything else is a bug in the toolkit and
keeps its traceback.

The input errors are also ``ValueError`` so that code written against the
earlier API (``except ValueError``) keeps working.
"""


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
