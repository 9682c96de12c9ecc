name: "thesis\r"
geometry:
  a: 0.2      # upper (parallelogram) link length
  b: 0.2      # lower (actuated) link length
  e: 0.16     # |B A_i|, base triangle radius
  u: 0.12     # |P C_i|, moving platform radius
  d: 0.4      # wheel track
  h: 0.2      # height of the Delta base B above the floor plane of M
  r: 0.08     # wheel radius
  l_a: 0.2    # cart mass centre A, behind M (same side as B)
  l_b: 0.1    # Delta base B, behind M
inertia:
  m_a: 0.2       # each end mass of an upper link
  m_b: 0.5       # lower link (uniform rod)
  m_p: 0.8       # moving platform
  m_c: 7.5       # cart
  I_p: 0.00034   # platform about the vertical
  I_c: 0.13982   # cart about the vertical through A
  I_f: 0.00045   # wheel + rotor about its axis
gravity: 9.81
limits:
  q_min:    [-10, -10, 0.65, 0.65, 0.65]
  q_max:    [ 10,  10, 1.65, 1.65, 1.65]
  qd_max:   [2, 2, 2, 2, 2]
  qdd_max:  [5, 5, 5, 5, 5]
  qddd_max: [50, 50, 50, 50, 50]
  tau_min:  [-1, -1, -3, -3, -3]
  tau_max:  [ 1,  1,  3,  3,  3]
  h_min: 0.001
  h_max: 0.25
friction:
  viscous: [0, 0, 0, 0, 0]     # N m s/rad
  coulomb: [0, 0, 0, 0, 0]     # N m
  coulomb_velocity: 0.01       # rad/s, smoothing of tanh(qd/v)
dynamics: coupled              # coupled | thesis | thesis_simplified
singularity_tolerance: 1.0e-6
