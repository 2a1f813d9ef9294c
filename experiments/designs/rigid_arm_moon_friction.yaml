# Sec. VI.C: the Earth prototype of Sec. VI.A with viscous friction c_v = 50 kg m^2/s on both
# joints (system 1 here, built by `add`), and the Moon arm it requires: Pi_cv = 1.49e5 (Eq. 18),
# so the Moon joints need c_v of about 6630 kg m^2/s. g, m1 and J1xx are the Moon's (Table 1).
system: ../systems/rigid_arm_earth.yaml
add:
  cv1: 50 kg*m^2/s
  cv2: 50 kg*m^2/s
name: moon_arm_friction
description: Moon arm dynamically equivalent to the Earth arm with friction (paper Sec. VI.C)
fix:
  g: 1.64 m/s^2
  m1: 60 kg
  J1xx: 0.044 kg*m^2
