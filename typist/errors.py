"""The error every layer may raise for bad input or configuration (the CLI's exit 2): it is found, and
said in one line, before anything moves."""


class InputError(ValueError):
    """Bad input or configuration: exit 2."""
