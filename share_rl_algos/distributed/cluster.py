"""Connecting to Ray: a local instance by default, an existing cluster by address, with clear errors."""

from __future__ import annotations

import os
import socket
from typing import Any


class ClusterUnreachableError(ConnectionError):
    """``address`` names a Ray cluster this machine cannot reach."""


def require_ray():
    """Import Ray, or explain how to install it."""
    try:
        import ray
    except ImportError as err:  # pragma: no cover - ray is in the test extra
        raise ImportError("share_rl_algos.distributed needs Ray: pip install 'share-rl[distributed]' "
                          "(or pip install 'ray>=2.9,<3')") from err
    return ray


def _host_port(address: str) -> tuple[str, int] | None:
    """``"host:port"`` or ``"ray://host:port"`` -> ``(host, port)``; ``None`` for ``"auto"``/``"local"``."""
    if address in ("auto", "local"):
        return None
    rest = address.split("://", 1)[-1].rstrip("/")
    host, sep, port = rest.rpartition(":")
    if not sep or not port.isdigit():
        raise ValueError(f"Ray address {address!r} must look like 'host:port' or 'ray://host:port' (or 'auto')")
    return host.strip("[]"), int(port)


def check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """Open (and close) a TCP connection to ``address`` so an unreachable cluster fails fast and clearly.

    :raises ClusterUnreachableError: nothing answers at ``address`` within ``timeout_s``.
    """
    target = _host_port(address)
    if target is None:
        return
    try:
        with socket.create_connection(target, timeout=timeout_s):
            pass
    except OSError as err:
        raise ClusterUnreachableError(
            f"cannot reach the Ray cluster at {address!r} ({err.__class__.__name__}: {err}). Start it there with "
            f"`ray start --head --port={target[1]}`, check the host, port and firewall, or pass address=None to "
            "start a local Ray instance on this machine.") from None


def connect(address: str | None = None, num_cpus: int | None = None, namespace: str = "share_rl",
            **init_kwargs: Any) -> dict[str, Any]:
    """Initialize Ray once per process and return ``ray.cluster_resources()``.

    :param address: ``None`` starts a local instance (``num_cpus`` logical CPUs, default the core
        count); ``"host:port"``/``"ray://host:port"``/``"auto"`` joins an existing cluster.
    :param num_cpus: logical CPUs of a local instance (ignored when joining a cluster).
    :param namespace: Ray namespace of the named actors (a restarted learner finds its actors there).
    :param init_kwargs: passed to ``ray.init``.
    :raises ClusterUnreachableError: ``address`` cannot be reached.
    """
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # before ray is imported: no usage reporting
    if address is not None:
        check_reachable(address)
    ray = require_ray()
    if ray.is_initialized():
        return ray.cluster_resources()
    init_kwargs.setdefault("include_dashboard", False)
    init_kwargs.setdefault("logging_level", "WARNING")
    init_kwargs.setdefault("configure_logging", True)
    if address is None:
        init_kwargs.setdefault("num_cpus", num_cpus or os.cpu_count() or 1)
    try:
        ray.init(address=address, namespace=namespace, **init_kwargs)
    except ConnectionError as err:
        raise ClusterUnreachableError(
            f"could not connect to a Ray cluster at {address!r}: {err}. Start one with `ray start --head`, "
            "or pass address=None for a local instance.") from err
    return ray.cluster_resources()
