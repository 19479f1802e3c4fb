"""Many platelets: the Fokker-Planck orientation statistics of Brownian platelets, the stresslet and the
dilute suspension's rheology, rigid and flexible."""
