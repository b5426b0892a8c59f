"""asymov-ompl: hybrid task-and-motion planning after aSyMov (Cambon, Gravot, Alami, ECAI 2004)."""

__version__ = "0.1.0"
