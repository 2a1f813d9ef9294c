"""equiv_bench: a MuJoCo testbench for the dynamic equivalence of controlled manipulators.

Data flows one way, through sub-packages named for the stages: :mod:`similitude` (system
files, pi groups, design, scale factors) -> :mod:`models` (MJCF generators) and :mod:`mjcf`
(scaling any MJCF) -> :mod:`control` (controllers) -> :mod:`experiment` (simulation and
comparison) -> :mod:`output` (report, plots, video) and :mod:`tolerances` (many runs).
"""

__version__ = "0.1.0"
