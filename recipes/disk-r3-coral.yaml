# Hyperbolic disk of radius 3 grown upward like coral (embed.printable), its walls within the overhang limit: few supports
# (the crease of its folded core rests on the plate; the walls stand within 35 deg of vertical and climb away from it)
name: disk-r3-coral
surface: {kind: disk, radius: 3, edge_length: 0.1}
embed:   {seed: 0, printable: 0.03, printable_deg: 35, time_limit_s: 1200}
thicken: {scale_mm: 14, thickness_mm: 1.6}
support: {base: plate}
