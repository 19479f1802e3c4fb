"""Scene parameters inferred from measurements: weighted least squares with the exact Jacobian
(:mod:`dynplate.sensitivity`), standard errors and correlations from the Gauss-Newton covariance,
profiles of chi^2 (``dynplate infer``)."""
