"""Importers: public data -> :class:`~taopdp.instance.Instance` (the readers in
:mod:`taopdp.readers` parse the files).

``tntp_network``
    TNTP files -> road network (units, lanes, zone connectors).
``tntp_folder``
    Finding a TNTP folder's files and their units.
``endpoints``
    UAV start/end vertices: explicit pairs or a far-apart pair.
``tntp``
    TNTP network -> single-flight instance (``taopdp import-tntp``).
``gv_lines``
    GV loop lines and their UAVs for an instance (``taopdp import-tntp --gv-lines``).
``chao``
    Chao TOP / Tsiligirides OP benchmark -> node-based instance.

The paper's Sioux Falls instances are in :mod:`taopdp.presets`.
"""

from taopdp.importers.chao import instance_from_chao
from taopdp.importers.endpoints import far_apart_pair, parse_uavs
from taopdp.importers.tntp import instance_from_tntp, instance_from_tntp_dir
from taopdp.importers.tntp_folder import KNOWN_TNTP, TntpFiles, find_tntp_files
from taopdp.importers.tntp_network import LENGTH_UNITS, drop_zone_connectors, lanes_from_capacity, network_from_tntp

__all__ = ["KNOWN_TNTP", "LENGTH_UNITS", "TntpFiles", "drop_zone_connectors", "far_apart_pair", "find_tntp_files",
           "instance_from_chao", "instance_from_tntp", "instance_from_tntp_dir", "lanes_from_capacity",
           "network_from_tntp", "parse_uavs"]
