"""RL agents (one readable file per algorithm)."""
