"""Small FMUs for testing the master without the project's plant and controller FMUs."""
