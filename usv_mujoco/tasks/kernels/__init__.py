"""The tasks' scoring rules, compiled: one module per VRX scoring plugin (one definition each, run inside the
kernel's step loop or step by step in Python), and the task state they share (:mod:`.score`)."""
