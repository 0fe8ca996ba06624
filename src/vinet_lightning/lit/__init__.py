"""LightningModules, losses, metrics and the LightningCLI class."""
