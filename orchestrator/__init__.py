"""ctt: virtual conventional triaxial tests with real DEM solvers (LIGGGHTS, YADE).

Conventions, used everywhere: SI units; compression positive for stresses and strains.
"""

__version__ = "0.1.0"
