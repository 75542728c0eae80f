"""The task-file language: typed models, YAML I/O and checks."""
