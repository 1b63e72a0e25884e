"""The default skill set, on Pinocchio and coal (robot-dependent)."""
