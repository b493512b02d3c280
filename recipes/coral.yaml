# Coral: a radius-3 disk hung under gravity from its centre, then turned to reach upward, on a pedestal
# The embed takes about 3.5 minutes on 2 cores, nearly all of it the settle under gravity (its status line says how the energy still falls)
name: coral
surface: {kind: disk, radius: 3, edge_length: 0.1}
embed:   {seed: 0, gravity: 0.0015, pins: [centre]}
thicken: {size_mm: 110, thickness_mm: 1.6}
support: {base: pedestal, orient: [180, 0, 0]}
