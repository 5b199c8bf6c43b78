"""The ``ballbot`` command line (docs/design.md §1).

- :mod:`.entry`: the console script: installs the stop-signal handlers and the watchdog first,
  then imports the rest, so that Ctrl-C during start-up is one line and status 130.
- :mod:`.app`: the parser and the dispatch to a subcommand; bad input is one ``ballbot: error:``
  line and status 2.
- :mod:`.commands`: one module per subcommand.

``python -m ballbot.cli …`` is the same as ``ballbot …``. Nothing is imported here, so that the
entry point's guard is in place before numpy, MuJoCo or Rerun load.
"""
