"""The one kind of error every `autogyro` command reports as one line on stderr, exit 2."""


class UsageError(ValueError):
    """Bad input a user can fix (a path, a file, options that do not go together); the
    message is one line naming what and why."""
