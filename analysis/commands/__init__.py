"""The sub-commands of ``indindo``: one module each, with ``configure(parser)`` and
``run(args) -> int`` (``analysis.cli`` imports a command's module only when it runs)."""
