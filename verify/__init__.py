"""Numeric reference (numpy/scipy, typed from the papers), tests, report.

Nothing in verify/ imports derive/: the reference is the second road to
every number the generated C computes.
"""
