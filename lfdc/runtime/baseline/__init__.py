"""The paper's naive-SAC baseline for the behaviour tasks (intruder attack, leader follower).

``env`` wraps the simulator as a gymnasium env, ``rewards`` holds the hand-made rewards,
``train`` trains SB3's SAC and evaluates a saved model with the shared success checks.
Importing this package does not import torch or SB3; only :mod:`.train` does.
"""
