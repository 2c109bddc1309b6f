"""Command-line conventions of the project's tools (no rclpy): bad input gives one line on stderr,
'<program>: <what is wrong>', and exit code 2 (argparse's usage errors included)."""
import argparse
import sys

EXIT_BAD_INPUT = 2


class UsageError(ValueError):
    """Bad command-line input; the message is the one line printed."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse that raises UsageError instead of printing the usage and exiting."""

    def error(self, message):
        raise UsageError(message)


def bad_input(program: str, error) -> int:
    """Print the one line for `error` and return the exit code for bad input."""
    print(f'{program}: {error}', file=sys.stderr)
    return EXIT_BAD_INPUT
