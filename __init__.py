"""hyperjump: planning in-hand manipulation with multi-fingered hands (rolling contacts and
finger gaiting), after D. Montana, *The Kinematics of Multi-Fingered Manipulation*.

The repository's top-level folders are this package's subpackages: ``hyperjump.models`` (the
paper's kinematics), ``hyperjump.problems`` (task files), ``hyperjump.planner`` (the
algorithms) and ``hyperjump.cli`` (the command line).
"""
