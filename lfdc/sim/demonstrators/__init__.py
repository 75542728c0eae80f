"""Scripted teleoperators and the recorder of their videos (each family's script lives with
its family, :mod:`lfdc.sim.families`)."""
