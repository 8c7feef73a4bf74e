"""Results of one run: records as DataFrames, run directories written and read back."""
