"""File-format readers: foreign formats -> plain data (no :class:`~taopdp.instance.Instance` here).

``tntp``
    TransportationNetworks ``*_net.tntp`` links, node coordinates (``*_node.tntp`` or GeoJSON),
    OD trips.
``chao``
    Orienteering benchmarks: Chao, Golden & Wasil (1996) TOP files and Tsiligirides (1984) OP files.

The builders in :mod:`taopdp.builders` turn this data into instances.
"""

from taopdp.readers.chao import OrienteeringData, detect_format, read_op, read_orienteering, read_top
from taopdp.readers.tntp import TntpLink, read_links, read_nodes, read_od

__all__ = ["OrienteeringData", "TntpLink", "detect_format", "read_links", "read_nodes", "read_od", "read_op",
           "read_orienteering", "read_top"]
