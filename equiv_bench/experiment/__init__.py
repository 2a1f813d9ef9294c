"""Experiments: two systems and a controller -> two trajectories -> one verdict.

``files`` (experiment files), ``reference`` (joint references in tau), ``simulate`` (one
closed-loop MuJoCo run), ``runner`` (both systems of an experiment) and ``compare``
(nondimensional trajectories and their comparison).
"""
