"""Every command of the command line as a Python function: the same inputs (a scene, or a platelet for the
rigid answers), the same checks before any work, and a result with the fields the command prints
(:class:`~dynplate.api.result.Result`; a trajectory for ``simulate``). The command line is a thin
layer over these; ``import dynplate as dp`` exports them (``dp.omega``, ``dp.simulate``, ...)."""
