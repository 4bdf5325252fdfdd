"""A Cyclone DDS configuration confined to this machine (127.0.0.1, no multicast).

For tests, benchmarks and demos: participants find each other by unicast on the loopback
interface only, so nothing leaves the machine and a run in one DDS domain does not see
the runs of other domains (pick a random :func:`free_domain_id` per run).

Examples
--------
>>> from perimctl.bridge.localhost import loopback_uri
>>> "127.0.0.1" in loopback_uri() and "<AllowMulticast>false</AllowMulticast>" in loopback_uri()
True
"""

from __future__ import annotations

import os
import secrets

__all__ = ["free_domain_id", "loopback_env", "loopback_uri"]


def loopback_uri(*, max_participants: int = 16) -> str:
    """The ``CYCLONEDDS_URI`` XML: loopback interface, unicast discovery of local peers.

    ``max_participants`` bounds the participant indices probed on 127.0.0.1 (each process
    with one participant takes one).
    """
    return (
        "<CycloneDDS><Domain><General>"
        '<Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>'
        "<AllowMulticast>false</AllowMulticast></General>"
        "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
        f"<MaxAutoParticipantIndex>{int(max_participants)}</MaxAutoParticipantIndex>"
        '<Peers><Peer address="127.0.0.1"/></Peers></Discovery>'
        "</Domain></CycloneDDS>"
    )


def free_domain_id() -> int:
    """A random DDS domain id in 1-200 (parallel runs on one machine do not meet)."""
    return 1 + secrets.randbelow(200)


def loopback_env(base: dict[str, str] | None = None) -> dict[str, str]:
    """``base`` (default: this process's environment) with :func:`loopback_uri` set."""
    env = dict(os.environ if base is None else base)
    env["CYCLONEDDS_URI"] = loopback_uri()
    return env
