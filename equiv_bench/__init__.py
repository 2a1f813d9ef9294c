"""equiv_bench: a MuJoCo testbench for the dynamic equivalence of controlled manipulators.

Data flows one way: system file (:mod:`system`) -> similitude (:mod:`pi_groups`,
:mod:`design`, :mod:`scaling`) -> MJCF (:mod:`models`) -> simulation with a controller
(:mod:`controllers`, :mod:`simulate`) -> nondimensional comparison and report
(:mod:`compare`, :mod:`report`).
"""

__version__ = "0.1.0"
