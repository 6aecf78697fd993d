"""How to move: velocity control, OMPL on the closure manifold, jumps, smoothing."""
