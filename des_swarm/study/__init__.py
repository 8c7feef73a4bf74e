"""Studies: experiments, sweeps, tuning and their statistics."""
