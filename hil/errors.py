"""Errors the CLI turns into one clear message and exit code 2."""


class HilError(Exception):
    """Bad input or configuration: the message names the file/key and what was expected."""


class DbcError(HilError):
    """A DBC file that cannot be loaded or lacks what the bench needs."""


class CycleError(HilError):
    """A drive cycle that cannot be loaded."""


class StepError(HilError):
    """An ECU raised while stepping; carries the virtual time and the node."""

    def __init__(self, t_s: float, node: str, detail: str):
        super().__init__(f"t={t_s:.3f} s, node {node}: {detail}")
        self.t_s = t_s
        self.node = node
