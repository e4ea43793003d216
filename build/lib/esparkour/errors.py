"""Errors a user can fix: the CLI prints them as one line and exits with status 2."""


class UserError(Exception):
    """Bad input: a config value, a missing or corrupt file. The message names the problem."""
