"""A ROS 2 bridge over DDS: the whole pipeline on live odometry and perimeter samples.

``perimctl bridge CONFIG.toml`` joins a ROS 2 graph with Cyclone DDS (no ROS installation
needed), subscribes to every robot's ``nav_msgs/Odometry`` and to one
``geometry_msgs/PolygonStamped`` per perimeter, runs the perimeter representation,
merge/split, allocation and navigation on them and publishes ``geometry_msgs/Twist`` on
every robot's ``cmd_vel`` at a fixed rate, plus the fitted perimeters
(``visualization_msgs/MarkerArray``) and each robot's assignment (``std_msgs/String``).

One job per module:

* :mod:`~perimctl.bridge.config` -- the TOML configuration and its validation;
* :mod:`~perimctl.bridge.core` -- the logic (:class:`BridgeCore`), free of DDS;
* :mod:`~perimctl.bridge.messages` -- the ROS 2 messages as Cyclone DDS IDL types;
* :mod:`~perimctl.bridge.node` -- the DDS node: messages in, :class:`BridgeCore`, messages out;
* :mod:`~perimctl.bridge.player` -- simulated unicycles over DDS (loopback tests, demos);
* :mod:`~perimctl.bridge.localhost` -- a Cyclone DDS configuration confined to 127.0.0.1.

The last four need the ``ros`` extra (``cyclonedds``); the first two do not.

Examples
--------
>>> import perimctl as pc
>>> text = '[[robots]]\\nname = "r1"\\n[[perimeters]]\\nname = "A"\\n'
>>> cfg = pc.bridge.bridge_config_from_toml(text)
>>> cfg.robots[0].odom, cfg.rate
('/r1/odom', 20.0)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from . import config, core  # noqa: F401
    from .config import (
        BridgeConfig,
        BridgeConfigError,
        PerimeterTopic,
        RobotTopics,
        bridge_config_from_toml,
        load_bridge_config,
    )
    from .core import BridgeCore, MeasuredMotion, TickOutput
else:
    from .._lazy import attach as _attach

    # submodules load on first use (perimctl._lazy)
    __getattr__, __dir__ = _attach(
        __name__,
        ("config", "core"),
        names={
            "BridgeConfig": "config", "BridgeConfigError": "config", "PerimeterTopic": "config",
            "RobotTopics": "config", "bridge_config_from_toml": "config",
            "load_bridge_config": "config", "BridgeCore": "core", "MeasuredMotion": "core",
            "TickOutput": "core",
        },
    )  # fmt: skip

__all__ = [
    "BridgeConfig",
    "BridgeConfigError",
    "BridgeCore",
    "MeasuredMotion",
    "PerimeterTopic",
    "RobotTopics",
    "TickOutput",
    "bridge_config_from_toml",
    "load_bridge_config",
]
