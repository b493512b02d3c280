# Paper template: a hyperbolic disk of radius 1.5 as annular strips (Thurston's and Taimina's paper model), glue tabs and numbers
name: paper-disk
make: [paper]
surface: {kind: disk, radius: 1.5, edge_length: 0.1}
paper:   {scale_mm: 40, page: A4, strip_width: 0.3}
