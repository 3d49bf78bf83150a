"""What the CLI and the app share: their fields read once into the problem (inputs)."""
