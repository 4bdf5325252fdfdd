"""A Cyclone DDS configuration confined to this machine (127.0.0.1, no multicast).

For tests, benchmarks and demos: participants find each other by unicast on the loopback
interface only, so nothing leaves the machine and a run in one DDS domain does not see
the runs of other domains (pick a random :func:`free_domain_id` per run).

Cyclone DDS reads its configuration from the environment variable ``CYCLONEDDS_URI``
when a process creates its first domain participant, so the variable must be set
before that: in the shell (``export CYCLONEDDS_URI="$(python -m perimctl.bridge.localhost)"``,
which prints :func:`loopback_uri`), in a child's environment (:func:`loopback_env`) or,
in this process, by :func:`use_loopback` (what ``perimctl bridge --loopback`` and
``perimctl bridge-play --loopback`` call before they join the graph).

Examples
--------
>>> from perimctl.bridge.localhost import loopback_uri
>>> "127.0.0.1" in loopback_uri() and "<AllowMulticast>false</AllowMulticast>" in loopback_uri()
True
"""

from __future__ import annotations

import os
import secrets
from collections.abc import MutableMapping

from ..errors import InputError

__all__ = ["free_domain_id", "loopback_env", "loopback_uri", "use_loopback"]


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


def use_loopback(environ: MutableMapping[str, str] | None = None) -> None:
    """Set ``CYCLONEDDS_URI`` to :func:`loopback_uri` in ``environ`` (default: ``os.environ``).

    Call it before the process creates its first DDS domain participant: Cyclone DDS
    reads the variable then, and a participant created earlier keeps the configuration
    it started with.

    Parameters
    ----------
    environ : mutable mapping of str to str, optional
        The environment to change (default: this process's, which Cyclone DDS reads).

    Raises
    ------
    InputError
        ``--loopback: CYCLONEDDS_URI is already set ...`` (one line) if the variable holds
        another configuration: the two would disagree on the network interface, and
        neither silently wins. An empty variable counts as unset; the loopback
        configuration itself is accepted.

    Examples
    --------
    >>> from perimctl.bridge.localhost import loopback_uri, use_loopback
    >>> env = {}
    >>> use_loopback(env)
    >>> env["CYCLONEDDS_URI"] == loopback_uri()
    True
    >>> use_loopback({"CYCLONEDDS_URI": "file:///etc/cyclonedds.xml"})
    Traceback (most recent call last):
    ...
    perimctl.errors.InputError: --loopback: CYCLONEDDS_URI is already set in the ...
    """
    env = os.environ if environ is None else environ
    current = env.get("CYCLONEDDS_URI", "").strip()
    uri = loopback_uri()
    if current and current != uri:
        shown = " ".join(current.split())
        if len(shown) > 60:
            shown = shown[:57] + "..."
        raise InputError(
            "--loopback",
            f"CYCLONEDDS_URI is already set in the environment ({shown}); "
            "unset it (env -u CYCLONEDDS_URI ...) or drop --loopback",
        )
    env["CYCLONEDDS_URI"] = uri


if __name__ == "__main__":  # pragma: no cover
    print(loopback_uri())
