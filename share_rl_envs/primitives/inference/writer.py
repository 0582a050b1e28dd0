"""The inferred net as YAML a person can read and edit: the net's own dict, with comments explaining every number."""

from __future__ import annotations

import json

from share_rl_envs.primitives.net import MPNet


def _flow(value) -> str:
    import yaml

    return yaml.safe_dump(value, default_flow_style=True, sort_keys=False, width=10**6).strip()


def _comment(lines: list[str], indent: str = "") -> list[str]:
    return [f"{indent}# {line}".rstrip() for line in lines]


def net_yaml(net: MPNet, header: list[str], comments: dict[str, list[str]]) -> str:
    """YAML text that :meth:`MPNet.from_yaml` reads back to ``net``.

    :param net: the net.
    :param header: comment lines at the top.
    :param comments: comment lines per primitive name, written above it.
    """
    data = net.to_dict()
    out = _comment(header) + [""]
    out += [f"name: {json.dumps(data['name'])}", f"start: {data['start']}", f"reset: {data['reset']}",
            f"terminal: {_flow(data['terminal'])}", "", "# what follows each primitive, by the outcome of its stop",
            "transitions:"]
    out += [f"  {source}: {_flow(edges)}" for source, edges in data["transitions"].items()]
    out += ["", "primitives:"]
    for prim in data["primitives"]:
        out += [""] + _comment(comments.get(prim["name"], []))
        out.append(f"- name: {prim['name']}")
        if prim.get("description"):
            out.append(f"  description: {json.dumps(prim['description'])}")
        out.append("  #          [x, y, z, a, b, c]")
        for key in ("modes", "setpoint", "setpoint_std"):
            out.append(f"  {key}: {_flow(prim[key])}")
        if "action" in prim:
            out.append("  # the policy drives these axes: action -1..1 maps onto low..high (m/s, rad/s)")
            out.append(f"  action: {_flow(prim['action'])}")
        if "limiter" in prim:
            out.append(f"  limiter: {_flow(prim['limiter'])}")
        out.append("  stop:")
        out += [f"  - {_flow(c)}" for c in prim["stop"]]
    return "\n".join(out) + "\n"
