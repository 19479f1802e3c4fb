"""Records as the command line prints them with ``--json``: valid JSON at any depth."""

import math


def json_safe(value):
    """``value`` with every float NaN (at any depth) as None and every infinity as "inf" / "-inf", so
    that the printed JSON is valid (the standard has neither)."""
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(item) for item in value]
    if isinstance(value, float):
        if math.isnan(value):
            return None
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
    return value
