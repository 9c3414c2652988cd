"""What a grading run is told: its options and the errors that stop the command."""
GRADER_VERSION = "1"
CELL_TIMEOUT = 10.0
NOTEBOOK_TIMEOUT = 60.0


class UsageError(Exception):
    """The command cannot run (unknown set, missing folder...)."""


class Options:
    """Timeouts of a run (part of every result's key: changing them regrades)."""

    def __init__(self, cell_timeout=CELL_TIMEOUT, timeout=NOTEBOOK_TIMEOUT):
        self.cell_timeout, self.timeout = float(cell_timeout), float(timeout)

    def key(self):
        """The options as a string, for the results' key."""
        return f"cell={self.cell_timeout:g};nb={self.timeout:g}"


