"""File-format readers: foreign formats -> plain data (no :class:`~taopdp.instance.Instance` here).

``tntp``
    TransportationNetworks ``*_net.tntp`` links and metadata, node coordinates (``*_node.tntp``
    or GeoJSON), OD trips, the README's units section.
``chao``
    Orienteering benchmarks: Chao, Golden & Wasil (1996) TOP files and Tsiligirides (1984) OP files.

``parse_xxx(text)`` turns a file's text into data; ``read_xxx(path)`` reads the file and calls it.
:mod:`taopdp.importers` turns this data into instances.
"""

from taopdp.readers.chao import (
    OrienteeringData,
    detect_format,
    parse_op,
    parse_orienteering,
    parse_top,
    read_op,
    read_orienteering,
    read_top,
)
from taopdp.readers.tntp import (
    TntpLink,
    parse_links,
    parse_metadata,
    parse_node_geojson,
    parse_node_table,
    parse_od,
    parse_units_section,
    read_links,
    read_metadata,
    read_nodes,
    read_od,
)

__all__ = ["OrienteeringData", "TntpLink", "detect_format", "parse_links", "parse_metadata", "parse_node_geojson",
           "parse_node_table", "parse_od", "parse_op", "parse_orienteering", "parse_top", "parse_units_section",
           "read_links", "read_metadata", "read_nodes", "read_od", "read_op", "read_orienteering", "read_top"]
