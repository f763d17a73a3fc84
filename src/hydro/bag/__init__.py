"""rosbag2 bags (MCAP by default), written, repaired and read with no ROS install needed.

Bags are written with ``mcap`` (:mod:`hydro.bag.write`), repaired after a killed recorder
(:mod:`hydro.bag.repair`) and read with ``rosbags`` (:mod:`hydro.bag.read`).

Messages are stored as the CDR bytes received from the middleware (``raw=True`` subscriptions), so a bag holds
exactly what crossed the wire. The custom ``hydro_msgs`` definitions are registered from their ``.msg`` files.

A bag survives its recorder (a SIGKILL, a crash, a power cut): :class:`BagWriter` closes the open chunk and
hands it to the operating system every :data:`FLUSH_PERIOD_S` (fsync'd, so a power cut loses no more), the
bag's ``custom_data`` is in the file from its first bytes, and every channel carries its type, offered QoS and
type hash. What a killed recorder leaves is an MCAP file without its summary and no ``metadata.yaml``;
:func:`repair_bag` (``hydro bag repair BAG``) rebuilds both from the file, dropping only the torn last record.

The layout is rosbag2's own (what ``ros2 bag record -s mcap`` writes): profile ``ros2``, one ``ros2msg``
schema per type, ``cdr`` channels with ``offered_qos_profiles`` and ``topic_type_hash`` metadata, a
``rosbag2`` metadata record with the serialized bag information at the end, and ``metadata.yaml`` (version 9)
beside the file. Bags written before by the ``rosbags`` writer read the same.
"""

from hydro.bag.read import (
    BagMessage,
    bag_custom_data,
    header_stamp_ns,
    raw_stamp_ns,
    read_bag,
    read_bag_decoded,
)
from hydro.bag.repair import RepairResult, repair_bag
from hydro.bag.write import (
    CHUNK_SIZE,
    CUSTOM_DATA_RECORD,
    DAMAGED_SUFFIX,
    FLUSH_PERIOD_S,
    METADATA_VERSION,
    ROSBAG2_RECORD,
    STORAGE_PLUGINS,
    BagWriter,
    FlushStats,
    TopicRecord,
    bag_information,
    channel_metadata,
    metadata_json,
    qos_yaml,
    typestore_with,
    write_metadata_yaml,
)

__all__ = [
    "CHUNK_SIZE",
    "CUSTOM_DATA_RECORD",
    "DAMAGED_SUFFIX",
    "FLUSH_PERIOD_S",
    "METADATA_VERSION",
    "ROSBAG2_RECORD",
    "STORAGE_PLUGINS",
    "BagMessage",
    "BagWriter",
    "FlushStats",
    "RepairResult",
    "TopicRecord",
    "bag_custom_data",
    "bag_information",
    "channel_metadata",
    "header_stamp_ns",
    "metadata_json",
    "qos_yaml",
    "raw_stamp_ns",
    "read_bag",
    "read_bag_decoded",
    "repair_bag",
    "typestore_with",
    "write_metadata_yaml",
]
