"""The ``mmagents`` command line (installed as ``mmagents.cli``)."""
