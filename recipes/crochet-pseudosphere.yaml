# Crochet pattern: the pseudosphere from its narrow end, each round a horocycle e^row times the one before (Taimina's increase-every-N)
name: crochet-pseudosphere
make: [crochet]
surface: {kind: pseudosphere, y_min: 0.6, y_max: 8.0}
crochet: {scale_mm: 30, stitch_mm: 5, row_mm: 5, terms: US}
