"""Hyperspace jumps (paper §3.4): which finger lets go, where it re-engages, how it gets there.

A jump releases one finger while the others hold the object still with their holding
contact type (the baton's soft fingers, §3.5), then re-engages it elsewhere:

1. **Release** (``release.holding_check``; ``release.release_order``: which finger first):
   the remaining fingers must immobilise the object: the eq. 45 rank test with the
   contact-maintenance rows (v_z = 0) and frictional form closure of their holding contacts.
2. **Re-engagement** (``reengagement.reengage``): candidates are valid states of the released
   finger's closed chain onto the held object (``GraspedSystem.pose_residual``), sampled with OMPL
   (``planner.search.manifold``) under every limit of the new grasp, in four stages:

   * *draw*: OMPL samples of the manifold (and deterministic seeds: the fingertip opposite
     its present contact);
   * *rank*: every sample by a cheap estimate, the released finger's own room along the
     motion at its present rates, then its travel;
   * *verify*: the best few by looking ahead with velocity control along the goal's path
     (``lookahead``): the progress each finger may make before one of its limits is crossed.
     Candidates are ranked by those rooms, smallest first (the room for the next segment,
     then for the ones after: a lexicographic max-min), then by the fingertip's travel;
   * *refine*: locally, so that the answer does not depend on sampling luck: the coordinate
     that limits the released finger is moved to the far edge of its patch and the travel is
     minimised on the manifold (IPOPT).

   A candidate is *unbeatable* when each holding finger keeps the room of its run to its own
   first limit and the released finger's rooms reach the horizon: only a shorter travel could
   beat it, so it is not refined, and a seed that is unbeatable ends the search before any
   sampling (the baton's jumps take no random draw).
3. **Transit** (``transit.transit``): the free finger leaves along the contact normal,
   travels in joint space with OMPL (RRTConnect) kept clear of the object and the other
   fingers by FCL, and approaches along the new contact normal.

Rooms and horizons are in units of the goal's progress (``models.motion``: radians for a
rotation), not time: the path is the same at any speed.
"""
