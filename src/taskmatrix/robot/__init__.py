"""The robot layer: profiles, SRDF, and the Pinocchio model built from them (robot-dependent)."""
