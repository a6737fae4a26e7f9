"""Reinforcement learning: bases, policies, rollouts (and, later, DPG and FQI)."""
