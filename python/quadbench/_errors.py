"""The exception quadbench raises for bad input (the CLI's exit status 2)."""


class ScenarioError(ValueError):
    """A scenario, a set string or a sweep file the loader refuses.

    ``str(e)`` is the command line's message, ``"<file>:<line>:<column>:
    <dotted.key>: <problem>"``; the parts are attributes (``None`` when the
    loader does not know them).  For a scenario given as a dict, ``file`` is
    ``"<dict>"`` and ``line`` is a line of :attr:`toml`, the text the dict
    was written as.  ``from_set`` is true when a ``set`` entry (a ``--set``
    string) was refused.
    """

    def __init__(self, message, file=None, line=None, column=None, key=None, problem=None):
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.column = column
        # A --set string's key comes as "vehicle.mass (from --set)".
        self.from_set = bool(key) and key.endswith(" (from --set)")
        self.key = key[: -len(" (from --set)")] if self.from_set else key
        self.problem = problem
        self.toml = None
