# Coarse settings that exercise every rule in a few minutes (used by the tests):
# three scenarios of different kinds (mu(I) with gate, slope without gate, adherence)
# on a 1-2 cm mesh with 1 ms steps, stopped at 0.25 s. (With 2 ms steps on this mesh the
# adherence case inverts a triangle at its front at t = 0.12 s.)
defaults:
  h_min: 0.01
  h_max: 0.02
  dt: 0.001
  t_max: 0.25
  snapshot_times: [0.06, 0.18]

scenarios:
  mu_i_theta0:
    law: mu_i
  eta1_theta16_nogate:
    law: constant
    eta: 1.0
    theta: 16.0
    bed_length: 2.0
    gate: false
  eta1_theta0_nogate_adherence:
    law: constant
    eta: 1.0
    gate: false
    bed: adherence

figures:
  dpi: 80

verification:
  ny: 8
  tol: 1.0e-6
benchmark:
  nx: 4
  ny: 8
