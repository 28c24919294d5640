"""cohand: lab console for adaptive robot-to-human handovers (the `cohand` command)."""

__version__ = "0.1.0"
