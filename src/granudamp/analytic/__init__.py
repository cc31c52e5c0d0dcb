"""Analytical particle-damper models (thesis chapter 3) and an exact single-particle solver."""
