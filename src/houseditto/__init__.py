"""houseditto: build the articulation model of a whole indoor scene by poking it.

Importing the package is cheap: torch and pybullet are imported only by the modules that use them.
"""

__version__ = "0.1.0"
