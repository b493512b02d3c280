"""The thicken stage's implementation: a surface at print scale made a watertight solid.

:mod:`~fabkit.fab.thicken.stage` is the entry (``thicken_surface``); it offsets
the surface on both sides (:mod:`~fabkit.fab.thicken.offset`, with the
normals and rim of :mod:`~fabkit.fab.thicken.geometry`), embosses labels and
ridges (:mod:`~fabkit.fab.thicken.emboss`, :mod:`~fabkit.fab.thicken.tile_edges`)
or sweeps the edges into a lattice (:mod:`~fabkit.fab.thicken.lattice`).
"""
