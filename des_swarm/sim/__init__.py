"""The discrete-event simulation: agent processes, the run, its recorders."""
