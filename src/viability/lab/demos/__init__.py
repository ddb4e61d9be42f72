"""Demos: the Panda in three IK stacks and a jerk-limited Panda joint.

* :mod:`~viability.lab.demos.ik` — the IK demo of ``viability demo ik``.
* :mod:`~viability.lab.demos.jerk` — the jerk-limited demo, measured by the benchmarks.
"""
