"""What robots know how to do: skill registry, PD skills and learned skills."""
