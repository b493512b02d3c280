# Hyperbolic disk of radius 3 grown upward like coral (embed.printable): it prints with no supports at all
# (the walls stand within 35 deg of vertical and climb away from the crease of the folded core, which rests
# on the plate; sunk 2.5 mm into a 5 mm plate, the crease's lowest folds are held by the plate; what still
# overhangs is small: no region over 10 mm^2, the most a printer bridges without drooping)
name: disk-r3-coral
surface: {kind: disk, radius: 3, edge_length: 0.1}
# (the soft repulsion: with the barrier, the printable walls fold this disk so tight that its hinge is softened away and a fold crosses itself; the check
# stage still confirms that nothing crosses and the wall fits)
embed:   {seed: 0, printable: 0.03, printable_deg: 35, time_limit_s: 1200, repulsion_kind: cutoff}
thicken: {scale_mm: 14, thickness_mm: 1.6}
support: {base: plate, supports: none, base_height_mm: 5, base_sink_mm: 2.5}
