"""Scaling any MJCF model by the similitude transform, and checking that both models move alike."""
