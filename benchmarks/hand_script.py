"""Yardstick: `equiv-bench run experiments/rigid_arm_sliding_mode.yaml` written by hand (issue 12).

Loads the two committed models, applies the experiment's sliding-mode law (Eq. 29-31; gains
designed on the Earth arm, mapped to the Moon arm by Eq. 27), compares q_hat and saves one plot.
Run: .venv/bin/python benchmarks/hand_script.py [OUT.png]
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import mujoco
import numpy as np

MODELS = Path(__file__).resolve().parents[1] / "models"
LAMBDA, K, DELTA = 10.0, 10.0, 0.17  # 1/s, 1/s^2, 1/s on the Earth arm (experiment file)
EARTH_SECONDS, GOAL = 5.0, np.array([np.pi / 2, -np.pi / 2])


def run(name: str, omega_earth: float) -> tuple[np.ndarray, np.ndarray]:
    m = mujoco.MjModel.from_xml_path(str(MODELS / f"{name}.xml"))
    d, M = mujoco.MjData(m), np.zeros((m.nv, m.nv))
    r = m.numeric("equiv_Omega").data[0] / omega_earth  # Omega of this arm over the Earth arm's
    lam, k, delta = LAMBDA * r, K * r**2, DELTA * r  # Eq. 31
    n = round(EARTH_SECONDS / r / m.opt.timestep)
    q = np.empty((n + 1, m.nq))
    for i in range(n):
        q[i] = d.qpos
        mujoco.mj_step1(m, d)  # M and bias forces at the current state
        mujoco.mj_fullM(m, d, M)
        sigma = lam * (d.qpos - GOAL) + d.qvel
        d.ctrl[:] = d.qfrc_bias - d.qfrc_passive + M @ (-lam * d.qvel - k * np.clip(sigma / delta, -1, 1))
        mujoco.mj_step2(m, d)
    q[n] = d.qpos
    return m.numeric("equiv_Omega").data[0] * m.opt.timestep * np.arange(n + 1), q


omega_earth = mujoco.MjModel.from_xml_path(str(MODELS / "rigid_arm_earth.xml")).numeric("equiv_Omega").data[0]
(tau1, q1), (tau2, q2) = run("rigid_arm_moon", omega_earth), run("rigid_arm_earth", omega_earth)
error = float(np.max(np.abs(q2 - q1)))
print(f"max |q_hat error| = {error:.3e}: {'EQUIVALENT' if error <= 1e-9 else 'NOT EQUIVALENT'}")
fig, ax = plt.subplots(figsize=(8, 4.5))
ax.plot(tau1, q1, lw=2.5, alpha=0.6)
ax.plot(tau2, q2, "--k", lw=1)
ax.set(xlabel="tau = Omega t", ylabel="q_hat, rad", title=f"Moon vs Earth arm: max error {error:.2e}")
fig.savefig(sys.argv[1] if len(sys.argv) > 1 else "hand_script_angles.png", dpi=110)
