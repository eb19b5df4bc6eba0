"""Evaluation: running episodes, metrics records, evaluation over tasks and cases, the comparison
over seeds, the method registry, and every figure's drawing (the figure registry).
"""
