"""``python -m mmagents``: the same as the ``mmagents`` command."""

from mmagents.cli.main import main

main()
