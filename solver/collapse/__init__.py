"""The granular column collapse: scenarios and configs, the moving and remeshed domain, the gate, recovery,
checkpoints, diagnostics and the time loop."""
