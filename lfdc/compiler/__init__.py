"""Learning from demonstration: pixels in, task graph out."""
