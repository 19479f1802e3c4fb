"""The Euler-Bernoulli beam (paper Eqs. 9-11): its grid on the BIM nodes, the loads the fluid puts on it
(Eqs. 6-8), its solution and the deformed centerline."""
