"""The ``lqr`` controller kind: LQR state feedback about the operating point, continuous and sampled designs."""
