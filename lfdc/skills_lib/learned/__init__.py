"""Learned contact skills: the goal classifier C(I), the contact env, multi-robot SAC, the learned skill."""
