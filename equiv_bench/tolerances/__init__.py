"""Many runs: pi-group sensitivity (Sec. IV.A), Monte Carlo sweeps and the executors they run on."""
