"""Runs: the Scenario value, its setpoints, preparing it, the step loop, the log and a run's outputs."""
