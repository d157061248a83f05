"""Library exceptions and the warning category.

Every error a user can cause (a bad file, a missing signal, an impossible
parameter) is raised as a subclass of :class:`SkatesimError` with a message
that says what is wrong and how to fix it. The classes also derive from the
built-in exception a Python user would catch (``ValueError``, ``KeyError``,
``TypeError``), so ``except ValueError`` works outside the CLI. The CLI
prints the message and exits with status 2, without a traceback.

Every warning that goes into a summary is also emitted with
:func:`warnings.warn` as a :class:`SkatesimWarning`.

Examples
--------
>>> issubclass(ParameterError, ValueError), issubclass(MissingSignalError, KeyError)
(True, True)
"""

import warnings as _warnings


class SkatesimError(Exception):
    """Base class of all errors skatesim raises on purpose."""

    def __str__(self) -> str:
        # KeyError quotes its message; a skatesim message is prose, printed as written.
        return str(self.args[0]) if len(self.args) == 1 else super().__str__()


class TrialFormatError(SkatesimError, ValueError):
    """A trial file is malformed or inconsistent (names file, column, row)."""


class MissingSignalError(SkatesimError, KeyError):
    """A model needs signals the trial does not have (names them)."""


class GapError(MissingSignalError):
    """A signal a model needs has gaps (NaN) where it is needed.

    Attributes
    ----------
    signals : tuple of str
        The needed signals that have gaps; ``--window auto`` uses them to find
        the longest window where all are valid.
    """

    def __init__(self, message: str, signals=()):
        super().__init__(message)
        self.signals = tuple(signals)


class TrialTooShortError(SkatesimError, ValueError):
    """A trial is too short for the requested model or analysis."""


class UnitsError(SkatesimError, ValueError):
    """Values do not look like the units the metadata claims."""


class ParameterError(SkatesimError, ValueError):
    """A model parameter or option is unknown, missing or out of its physical range."""


class OutputError(SkatesimError, OSError):
    """An output location cannot be used (is a file, unwritable, or would overwrite an input)."""


class ModelContractError(SkatesimError, TypeError):
    """An object given as a model misses part of :class:`skatesim.models.base.Model`."""


class SkatesimWarning(UserWarning):
    """Something the user should know about a result (also listed in the summary's warnings)."""


def warn(message: str, stacklevel: int = 3) -> None:
    """Emit ``message`` as a :class:`SkatesimWarning`."""
    _warnings.warn(message, SkatesimWarning, stacklevel=stacklevel)
