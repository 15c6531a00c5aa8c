"""Terrain and scene geometry: meshes with materials, generators, loaders, ray casting and collision.

This package knows nothing of radio waves; it depends on numpy, trimesh, embreex and python-fcl.
"""
