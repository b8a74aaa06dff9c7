"""VRX tasks: the task files, the life cycle and scoring, the task runner."""
