"""Error types that map to the exit codes of the command-line tool.

0 success, 1 internal error, 2 usage or bad input, 3 valid input but no result.
Library code raises these; the CLI turns them into one line on stderr and the exit code.
"""

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_NO_RESULT = 3


class GraspToolError(Exception):
    """Base class: a problem the user can act on, reported without a traceback."""

    exit_code = EXIT_INTERNAL


class InputError(GraspToolError):
    """Missing, unreadable, malformed or unusable input (file, cloud, config, option)."""

    exit_code = EXIT_BAD_INPUT


class ConfigError(InputError):
    """A YAML config that does not parse or does not validate."""


class OutputError(InputError):
    """An output location that cannot be written."""


class NoResultError(GraspToolError):
    """Valid input, but no grasp or no plan was found."""

    exit_code = EXIT_NO_RESULT
