"""The paper's mathematics: rigid motion, chains, surfaces, contacts, the grasped system.

Layer rule: ``models`` imports only numpy, scipy, casadi, trimesh and fcl; nothing from
``problems``, ``planner`` or ``cli``.
"""
