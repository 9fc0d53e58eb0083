"""The one error type for a user's mistake (bad file, bad value, unusable start): one line, exit status 2."""


class UserError(Exception):
    """A mistake the user can fix. Its message is one line that names the file:line or the value and what to do."""
