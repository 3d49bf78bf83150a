"""The agents layer: messages, bus, the paper's Control and Supervisory agents, policies.

- :mod:`~mmagents.agents.protocol` and :mod:`~mmagents.agents.bus`: the messages and how
  they travel;
- :mod:`~mmagents.agents.control` (the abstract Control agent),
  :mod:`~mmagents.agents.joint`, :mod:`~mmagents.agents.mobile_base`: the Control agents;
- :mod:`~mmagents.agents.policies` (footstep policies, each holding its move rule, and their
  registry) and :mod:`~mmagents.agents.sweep` (the closed forms of a move along one axis);
- :mod:`~mmagents.agents.footsteps`: a solve's footsteps (their sizes and policy);
- :mod:`~mmagents.agents.team`: what a robot's team is (a plan) and spawning it;
- :mod:`~mmagents.agents.runtime`: what a runtime is (how the rounds reach the agents; the
  runtimes are in :mod:`mmagents.runtimes` and :mod:`mmagents.xmpp`);
- :mod:`~mmagents.agents.schema`: message contents to and from dicts (traces, the wire);
- :mod:`~mmagents.agents.supervisor` (the round loop) and :mod:`~mmagents.agents.checks`
  (how it vets a proposal); :mod:`~mmagents.agents.breakdown` and
  :mod:`~mmagents.agents.faults`: agents that never move, or that fail on purpose.
"""
