# The dress: an annulus of radii 1 to 2.5 hung under gravity from its waist, with a ruffled hem
name: annulus-dress
surface: {kind: annulus, inner_radius: 1.0, outer_radius: 2.5, edge_length: 0.1}
embed:   {seed: 0, gravity: 0.001, pins: [boundary_inner]}
thicken: {size_mm: 100, thickness_mm: 1.6}
support: {base: rim}
