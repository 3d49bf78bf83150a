"""The agents on a real agent platform: SPADE agents exchanging FIPA messages over XMPP.

``solve(..., runtime="spade")`` runs a solve's agents as SPADE agents (in this process, or
served by ``mmagents agents serve`` in others, on this machine or not) and its supervisor
over XMPP; ``pip install 'mmagents[spade]'``. :mod:`~mmagents.xmpp.server` starts the
embedded server (127.0.0.1 only), :mod:`~mmagents.xmpp.codec` maps the contract net onto
FIPA performatives and JSON, :mod:`~mmagents.xmpp.runtime` holds the supervisor's bus and
the agents' hosts, :mod:`~mmagents.xmpp.platform` ties them together for a Solver.
"""
