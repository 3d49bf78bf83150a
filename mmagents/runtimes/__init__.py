"""Runtimes: how a solve's contract-net rounds reach its agents (:mod:`~.runtime`).

- :class:`DirectRuntime`: the agents in this process, each round's exchanges as calls;
- :class:`BusRuntime`: message by message on a bus, in this thread or a thread per agent
  (a trace, a round timeout, fault injection);
- :class:`~mmagents.xmpp.platform.SpadeRuntime`: SPADE agents over XMPP (the spade extra).
"""

from mmagents.agents.runtime import Answer, Attempt, Record, Runtime
from mmagents.runtimes.direct import DirectRuntime
from mmagents.runtimes.messages import BusRuntime

__all__ = ["Answer", "Attempt", "BusRuntime", "DirectRuntime", "Record", "Runtime"]
