"""Files: the commit protocol every run file is written with, and the trajectory and Brownian schemas
with their readers."""
