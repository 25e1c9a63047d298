"""Batch, report and benchmark subcommands (being written)."""


def add_commands(subparsers) -> None:
    return None
