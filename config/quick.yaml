# Coarse settings that exercise every rule in a few minutes (used by the tests): the
# paper's 11 scenarios (as in config.yaml) on a 1.5-3 cm mesh with fixed 1 ms steps (the
# paper's; on this mesh the default Courant control would take 2-4 ms steps, and the pinned
# values of tests/pipeline were measured with 1 ms), stopped at t = 0.2 s, so that every figure
# and every claim of the report is drawn from real runs (coarse and short: the verdicts of this
# report say nothing about the paper).
# (With 2 ms steps on a 1 cm mesh the adherence case inverts a triangle at its front at 0.12 s.)
defaults:
  h_min: 0.015
  h_max: 0.03
  dt: 0.001
  dt_control: fixed
  t_max: 0.2
  snapshot_times: [0.06, 0.12, 0.18]

scenarios:
  mu_i_theta0: {law: mu_i}
  eta1_theta0: {law: constant, eta: 1.0}
  eta0p1_theta0: {law: constant, eta: 0.1}
  eta10_theta0: {law: constant, eta: 10.0}
  mu_i_theta16: {law: mu_i, theta: 16.0, bed_length: 2.0}
  eta1_theta16: {law: constant, eta: 1.0, theta: 16.0, bed_length: 2.0}
  eta1_theta0_nogate: {law: constant, eta: 1.0, gate: false}
  eta1_theta16_nogate: {law: constant, eta: 1.0, theta: 16.0, bed_length: 2.0, gate: false}
  eta1_theta0_nogate_adherence: {law: constant, eta: 1.0, gate: false, bed: adherence}
  eta1_theta0_mub4p8: {law: constant, eta: 1.0, mu_b: 4.8}
  eta1_theta0_wall25p5: {law: constant, eta: 1.0, mu_w: 0.477}

figures:
  dpi: 60

# a checkpoint every second (the pipeline test kills a job and resumes it)
checkpoint_every: 1

verification:
  ny: 8
  increment_tol: 1.0e-6
benchmark:
  nx: 4
  ny: 8

# A small speed-against-error sweep (coarse, short: the numbers say nothing about the paper).
speed_vs_error:
  cases:
    eta1_theta0: {law: constant, eta: 1.0}
  base: {h_min: 0.02, h_max: 0.04, dt: 0.002, dt_control: fixed, min_iterations: 20, t_max: 0.1}
  reference: mesh
  sweeps:
    mesh:
      - {h_min: 0.03, h_max: 0.06}
      - {h_min: 0.02, h_max: 0.04}
      - {h_min: 0.015, h_max: 0.03}
    iterations:
      - {min_iterations: 10}
      - {min_iterations: 20}
    plain_alg:
      - {accelerator: none, min_iterations: 10}
    # three levels of one setting divided by a fixed ratio: an observed order in the report
    tolerance:
      - {residual_tol: 0.1}
      - {residual_tol: 0.01}
      - {residual_tol: 0.001}


# Coarse mesh ladders (three levels and one changed setting: the table, orders and figure are drawn; the numbers
# say nothing about convergence at paper resolution).
mesh_ladders:
  cases:
    eta1_theta0: {law: constant, eta: 1.0}
  base: {dt_control: fixed, min_iterations: 20, t_max: 0.1}
  ladder: [mesh_and_step]
  snapshot_times: [0.05]
  sweeps:
    mesh_and_step:
      - {h_min: 0.032, h_max: 0.064, dt: 0.004}
      - {h_min: 0.016, h_max: 0.032, dt: 0.002}
      - {h_min: 0.008, h_max: 0.016, dt: 0.001}
    half_step:
      - {h_min: 0.016, h_max: 0.032, dt: 0.001}

# Coarse versions of the hard cases (short: the checks run, the numbers say nothing about stability at paper resolution).
hard_cases:
  base: {h_min: 0.03, h_max: 0.06, dt: 0.002, min_iterations: 20, t_max: 0.1}
  refined: {h_min: 0.02, h_max: 0.04}
  cases:
    eta0p05: {law: constant, eta: 0.05}
    mu_i_eta_min0p05: {law: mu_i, eta_min: 0.05}
    adherence: {law: mu_i, bed: adherence}
    theta25: {law: mu_i, theta: 25.0, bed_length: 2.0}
    tall_a4: {law: mu_i, r0: 0.07, h0: 0.28, h_min: 0.015, h_max: 0.03}
    no_gate_dt4ms: {law: mu_i, gate: false, dt: 0.004}

# the paper's scheme on three scenarios of the claims (coarse: the report's column says nothing of the paper)
paper_scheme:
  settings: {numerics: paper, pressure_relaxation: 0.3}
  scenarios: [mu_i_theta0, eta1_theta0, eta1_theta0_nogate_adherence]

# a coarse, short peer comparison (two laws; the numbers say nothing about the peer's agreement)
peer_deposits:
  basilisk_noslip:
    peer: Basilisk (granular.h of Lagrée, Staron & Popinet 2011), no-slip bed, free-slip wall, no gate
    reference: config/reference/basilisk_noslip/{law}_level{level}.dat
    length_unit: 0.14
    levels: [7, 8]
    reference_law: mui
    base: {bed: adherence, mu_w: 0.0, gate: false, bed_length: 0.56, h_min: 0.03, h_max: 0.06, t_max: 0.2}
    laws:
      mui: {law: mu_i}
      eta1: {law: constant, eta: 1.0}

validation:
  lagree2011_a142:
    reference: config/reference/lagree2011/staron_cd_a1.42.dat
    length_unit: 0.005
    peers: config/reference/lagree2011/basilisk_fronts.csv
    scenario: {law: mu_i, h0: 0.324, r0: 0.2282, mu_s: 0.32, mu_2: 0.60, I0: 0.4, k: 0.196, eta_min: 1.71,
               bed: adherence, mu_w: 0.0, gate: false, bed_length: 1.0, dt: 1.0e-3, dt_control: courant,
               t_max: 0.37}
    meshes:
      - {h_min: 0.03, h_max: 0.06}
