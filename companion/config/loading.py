"""Loading a vehicle file of either kind by name or path."""
from __future__ import annotations


def load_vehicle_any(path: str):
    """A physical vehicle file, or an identified first-order one (``model: first_order``)."""
    from companion.config.identified import parse_identified
    from companion.config.schema import load_yaml_file
    from companion.config.vehicle import parse_vehicle, vehicle_path
    p = vehicle_path(path)
    data = load_yaml_file(p)
    if data.get("model") == "first_order":
        return parse_identified(data, p)
    return parse_vehicle(data, p)
