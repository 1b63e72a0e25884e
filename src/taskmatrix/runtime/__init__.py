"""The executor: clock, message routing, resource claims, trace."""
