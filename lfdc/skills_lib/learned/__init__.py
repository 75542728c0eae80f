"""Learned contact skills: the goal classifier C(I), the SAC env and policy, the learner."""
