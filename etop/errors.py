"""Errors etop raises on bad input; each carries one line that names the problem."""


class EtopError(ValueError):
    """Bad input to etop: a malformed file, an invalid instance, plan or option.

    The message is one line meant for the user; the CLI prints it and exits with status 2.
    """


class InfeasiblePlanError(EtopError):
    """A plan breaks the rules of its instance (raised by :func:`etop.evaluate_strict`)."""
