"""The searches: the rolling and gaiting search (velocity segments and hyperspace jumps), the
closure manifold OMPL samples, the object's path around obstacles, the within-mode search of
a parallel mechanism."""
