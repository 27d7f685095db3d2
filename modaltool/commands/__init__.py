"""Sub-commands of the ``modaltool`` CLI, one module each (registered in :mod:`modaltool.cli`)."""
