"""The web console: a real person collaborates with a (simulated or real) robot."""
