"""Terrain and scene geometry: meshes with materials, generators, loaders, ray casting and collision.

Modules: :mod:`terrain.scene` (Scene, truth queries ``agl_true_m``, ``nearest_in_beam_m``),
:mod:`terrain.materials` (ITU-R P.2040 materials), :mod:`terrain.generators` (flat, tilted, fractal,
craters, rocks, city blocks), :mod:`terrain.loaders` (mesh files, height rasters), :mod:`terrain.rays`
(RayCaster: a backend by name; the Embree one in :mod:`terrain.ray_embree`, the FCL one in
:mod:`terrain.ray_fcl`, what they share in :mod:`terrain.ray_base`), :mod:`terrain.collision` (FCL contact
and clearance). The benchmarks of ray casting are in :mod:`flightsim.bench.rays`.

This package knows nothing of radio waves; it depends on numpy, trimesh, embreex and python-fcl (and Pillow,
through trimesh's image support, for PNG/TIFF height rasters).
"""
