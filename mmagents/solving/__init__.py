"""Solving one problem: :func:`solve` and the :class:`Solver`, their attempts and restarts.

Also the runtime a solve's options choose, the message records of a trace and the DLS IK
baseline the agents are compared with.
"""
