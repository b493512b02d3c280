# Your own mesh: a regular hyperbolic heptagon of circumradius 2, drawn as seven triangles in the Poincare disk (recipes/meshes/heptagon.obj)
name: heptagon-mesh
surface: {kind: mesh, path: meshes/heptagon.obj, model: poincare_disk, edge_length: 0.1}
embed:   {seed: 0}
thicken: {size_mm: 100, thickness_mm: 1.6}
support: {base: pedestal}
