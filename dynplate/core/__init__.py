"""What is simulated and how it is asked for: the platelet and its discretisation, the beam model's
switches, scenes (TOML in, validated) and physical units, parameter limits and checks, the accuracy
ladder, the orientation convention."""
