"""The elementary moves' names, as the agents propose them (the paper's §2.2.1, Table 1)."""

#: A Joint agent's two moves.
UP, DOWN = "MoveUp", "MoveDown"
#: The Mobile base agent's four moves.
FORWARD, BACKWARD, RIGHT, LEFT = "MoveForward", "MoveBackward", "TurnRight", "TurnLeft"
#: Exact footsteps' third base move: both wheels at once, along an arc (never sideways).
ARC_LEFT, ARC_RIGHT = "ArcLeft", "ArcRight"
