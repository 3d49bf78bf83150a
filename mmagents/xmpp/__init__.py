"""The agents on a real agent platform: SPADE agents exchanging FIPA messages over XMPP.

``solve(..., runtime="spade")`` runs a solve's agents as SPADE agents (in this process, or
served by ``mmagents agents serve`` in others, on this machine or not) and its supervisor
over XMPP; ``pip install 'mmagents[spade]'``. :mod:`~mmagents.xmpp.server` starts the
embedded server (127.0.0.1 only), :mod:`~mmagents.xmpp.codec` maps the contract net onto
FIPA performatives and JSON, :mod:`~mmagents.xmpp.runtime` holds the supervisor's bus and
the agents' hosts, :mod:`~mmagents.xmpp.platform` ties them together for a Solver.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from types import ModuleType


def load_spade() -> ModuleType:
    """Import SPADE, leaving nothing in the temporary folder.

    SPADE imports pyjabber, whose file-upload service makes a folder in the temporary
    folder as it is imported (``pyjabber_xep0363_*``), used only by a server that serves
    uploads, which none of ours does. The import runs with a throw-away temporary folder,
    removed at once.

    Raises:
        ImportError: SPADE is not installed (``pip install 'mmagents[spade]'``).
    """
    if "spade" in sys.modules:
        return sys.modules["spade"]
    scratch = tempfile.mkdtemp(prefix="mmagents-spade-import-")
    saved = tempfile.tempdir
    tempfile.tempdir = scratch
    try:
        import spade
    finally:
        tempfile.tempdir = saved
        shutil.rmtree(scratch, ignore_errors=True)
    return spade


__all__ = ["load_spade"]
