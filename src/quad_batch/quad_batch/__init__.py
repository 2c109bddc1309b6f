"""quad-batch: matrices of missions flown on Ray, with a table and a summary of outcomes."""
