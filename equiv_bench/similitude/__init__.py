"""Similitude: a physical system with units -> its pi groups -> the equivalent system.

``units`` (pint-parsed quantities, exact dimensions), ``parameters`` (the catalogue of each
system kind), ``system`` (system files), ``pi_groups`` (Eq. 1, 2, 9), ``design`` (the
equivalent system, Tables 2-3, 5-6) and ``scaling`` (scale factors, Eq. 27).
"""
