# Crochet pattern: a hyperbolic disk of radius 2, 12 rounds of 5 mm, each round's count the exact circle 2 pi sinh r
name: crochet-disk
make: [crochet]
surface: {kind: disk, radius: 2}
crochet: {scale_mm: 30, stitch_mm: 5, row_mm: 5, terms: US}
