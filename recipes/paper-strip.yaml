# Paper template: the sea slug (every point within 1 of a geodesic segment of length 6) as strips between equidistant curves
name: paper-strip
make: [paper]
surface: {kind: strip, length: 6, width: 1.0, edge_length: 0.1}
paper:   {scale_mm: 30, page: A4}
