"""The application around the planner: the command line, ``hyperjump check``, the plan's files
(CSV, JSON), figures, the 3-D view, batches and progress on the terminal. Nothing in the
planning packages imports it."""
