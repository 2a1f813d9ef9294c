"""The prototype in the loop: logs of a built prototype in, its as-built parameters, the flight arm's predicted motion out.

- :mod:`~equiv_bench.identify.logs`: trajectory logs (CSV with ``name [unit]`` headers, or a run's own output).
- :mod:`~equiv_bench.identify.unknowns`: which parameters a planar arm's motion can reveal, their bounds.
- :mod:`~equiv_bench.identify.fit`: the least-squares problem over windows of a log, solved with ``mujoco.sysid``.
- :mod:`~equiv_bench.identify.identify`: identification with intervals, the unidentifiable flag, the as-built system.
- :mod:`~equiv_bench.identify.timing`: a prototype's controller timing (sample period, transport delay, sensors).
- :mod:`~equiv_bench.identify.prototype`: an experiment's prototype side simulated as built, with its delay.
- :mod:`~equiv_bench.identify.synthetic`: realistic logs from a simulated as-built arm (``make-log``).
- :mod:`~equiv_bench.identify.flight`: the as-built pi groups against the flight arm's, ranked; compensation check.
- :mod:`~equiv_bench.identify.predict`: the flight arm's motion predicted from a prototype log, with its bound.
- :mod:`~equiv_bench.identify.output`: the folders identify and predict write (JSON, system files, plots, sysid's HTML report).
"""
