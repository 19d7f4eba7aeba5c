"""Rigging (pure numpy): inverse kinematics, secondary-motion springs, baking to keys.

``ik`` solves chains of bones toward targets, ``physics`` integrates spring-damper
secondary motion with a fixed substep and caches it, ``bake`` turns evaluated
motion back into plain keys. The scene (:mod:`app.scene`) calls them in its
evaluation order: parents, then constraints, then children.
"""
