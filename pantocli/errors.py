"""Exception types; the CLI maps them to messages and exit codes."""

from __future__ import annotations


class PantoError(Exception):
    """Base class for errors the CLI reports without a traceback."""

    exit_code = 1


class ConfigError(PantoError):
    """Bad input: a model, run or study file, or a command-line override.

    Parameters
    ----------
    problems : list of str
        One line per problem, each naming the file and the field.
    """

    exit_code = 2

    def __init__(self, problems: list[str] | str):
        if isinstance(problems, str):
            problems = [problems]
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class ModelError(PantoError):
    """A configuration that validates but cannot be built into a model (e.g. a slack dropper in
    the static design). ``field`` is the dotted config field to change (the CLI names the file or
    option it came from)."""

    exit_code = 2

    def __init__(self, message: str, field: str | None = None):
        self.field = field
        super().__init__(message)


class ConvergenceError(PantoError):
    """The contact / dropper active set did not settle within a time step."""

    exit_code = 1


class StudyError(PantoError):
    """A study step cannot go on (missing earlier output, too many failed runs)."""

    exit_code = 1
