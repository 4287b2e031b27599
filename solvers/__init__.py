"""Bundled numba solvers (MPM, SPH, explicit FEM).

They take numpy arrays and parameter dataclasses, never foamgeo objects, so they can be
used on their own. Materials live in :mod:`solvers.materials`, shared by all three.
"""
