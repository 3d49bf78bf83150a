"""Many problems at once: :func:`solve_many` and the executor that runs them over processes."""
