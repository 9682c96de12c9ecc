# mpmplan robot file: the thesis robot (Ch. 5.3.2; parameters of Li, Xu & Liu, ICRA 2006).
# SI units, radians. Joint order of every 5-vector: [thL, thR, th1, th2, th3].
# Copy and edit; `mpm model --robot FILE --json` shows what was read. docs/robot-file.md lists
# every key; unknown keys are an error.
name: thesis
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
  m_p: 0.8       # mo