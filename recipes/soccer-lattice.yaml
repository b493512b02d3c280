# The hyperbolic soccer ball as a wire model: its tile edges alone, as 2 mm struts joined at the tiling's vertices, three layers deep
name: soccer-lattice
surface: {kind: tiling, pattern: soccer, depth: 3}
embed:   {seed: 0}
thicken: {mode: lattice, strut_mm: 2.0, size_mm: 90}
support: {base: pedestal}
