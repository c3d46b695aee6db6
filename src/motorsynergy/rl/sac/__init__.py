"""Soft Actor-Critic (Haarnoja et al. 2018, the SAC-v2 form with learned temperature), as in the reference."""
