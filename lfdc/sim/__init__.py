"""The simulated world: scenes, their generation, the pymunk table top, the overhead camera,
ground truth and the teleoperated demonstrators.

Nothing here knows about task graphs' execution or the compiler: the runtime acts on this
world and the compiler reads the videos it records, never the other way round.
"""
