"""The built-in solutions of VRX's perception tasks: what they sense and how they act on it (plain math on the
readings, as a competitor's code would be; the task runner wires them up)."""
