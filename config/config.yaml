# Study configuration. Validated against config/schema.yaml before any job runs.
# (The collapse scenarios of the paper are added by the pipeline issue.)
verification:
  ny: 32          # cells across each uniform layer
  tol: 1.0e-7     # ALG tolerance
benchmark:
  nx: 17          # about 10^4 degrees of freedom
  ny: 34
