"""Evaluation: episode runners, paper reproductions and reports (on top of envs and baselines)."""
