"""Planning: worlds and collision checking, the sequence-RRT, robot repositioning (OMPL)."""
