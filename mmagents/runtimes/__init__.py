"""Runtimes: how a solve's contract-net rounds reach its agents (:mod:`~.runtime`).

- :class:`CompiledRuntime`: the in-process default: each attempt in the compiled core (C++
  twins of the agents, the same Solutions), the rest as :class:`DirectRuntime` does it;
- :class:`DirectRuntime`: the agents in this process, each round's exchanges as calls;
- :class:`BusRuntime`: message by message on a bus, in this thread or a thread per agent
  (a trace, a round timeout, fault injection);
- :class:`~mmagents.xmpp.platform.SpadeRuntime`: SPADE agents over XMPP (the spade extra).
"""

from mmagents.agents.runtime import Answer, Attempt, Record, Runtime
from mmagents.runtimes.compiled import CompiledRuntime
from mmagents.runtimes.direct import DirectRuntime
from mmagents.runtimes.messages import BusRuntime

__all__ = [
    "Answer",
    "Attempt",
    "BusRuntime",
    "CompiledRuntime",
    "DirectRuntime",
    "Record",
    "Runtime",
]
