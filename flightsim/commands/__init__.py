"""Sub-commands of the ``flightsim`` command line, one module each.

A command module defines ``NAME`` (the sub-command), ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> int`` (the exit status). :mod:`flightsim.cli` finds them here.
"""
