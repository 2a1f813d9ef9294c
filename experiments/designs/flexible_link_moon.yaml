# Sec. VI.B: the Moon link equivalent to the Earth link. The material fixes E and rho_v,
# the Moon fixes g; length, section, hub inertia, Omega and the PD gains follow (Table 6).
system: ../systems/flexible_link_earth.yaml
name: moon_link
description: Flexible link for the Moon, dynamically equivalent to the Earth link (paper Table 6)
fix:
  E: 12.1 GPa
  rho_v: 498.2 kg/m^3
  g: 1.635 m/s^2
output: ../systems/flexible_link_moon.yaml
