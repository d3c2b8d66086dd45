"""The exceptions of etsdre, one per exit status of the ``etsdre`` command line."""


class Error(Exception):
    """Every error etsdre raises. ``exit_code`` is the CLI's exit status for the same failure."""

    exit_code = 1


class InputError(Error, ValueError):
    """Bad input: unknown key, wrong type or dimension, out-of-range value, unreadable file.

    The message names the file (or ``<dict>``, ``<yaml>``), the key and the expectation, as the
    CLI prints it (exit status 2).
    """

    exit_code = 2


class NumericalError(Error):
    """A numerical verdict: no admissible gamma, no stabilizing solution, a run that stopped,
    an optimizer that failed (the CLI's exit status 3).

    ``result`` holds the result object when one was computed (e.g. the run that stopped).
    """

    exit_code = 3

    def __init__(self, message, result=None):
        super().__init__(message)
        self.result = result


for _cls in (Error, InputError, NumericalError):
    _cls.__module__ = "etsdre"
