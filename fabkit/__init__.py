"""fabkit: print surfaces of prescribed intrinsic geometry, above all regions of the hyperbolic plane."""

__version__ = "0.1.0"
