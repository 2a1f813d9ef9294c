"""Distorted prototypes: the buildable design of least predicted deviation, its verification, its compensation."""
