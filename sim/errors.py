"""The one error type for a user's mistake (bad file, bad value, unusable start): one line, exit status 2."""


class UserError(Exception):
    """A mistake the user can fix. Its message is one line that names the file:line or the value and what to do."""


# The one line treehop-autopilot prints once its links are open and the vehicle is spawned; a
# ground station that started it waits for this line before it trusts a heartbeat on its ports.
AUTOPILOT_READY_PREFIX = "treehop-autopilot: ready:"
