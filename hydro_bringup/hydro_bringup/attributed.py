"""A topic's messages with the publisher that sent each: ``AttributedReader`` (raw bytes, publisher GID).

The driver must know who sent a ``valve_command`` or an ``estop`` (hydro.safety.valves.Commander,
EStopSources). The middleware knows: every sample carries its writer's GID
(``rmw_message_info_t.publisher_gid``). rclpy 7.1 (the Jazzy wheels) does not pass it on: the message info a
two-argument callback gets holds only ``source_timestamp``, ``received_timestamp``,
``publication_sequence_number`` and ``reception_sequence_number`` (measured), and the EventsExecutor every
node spins on refuses such a callback (``SystemError: null argument to internal routine``, measured).

So each reader is two subscriptions of the same topic and QoS: a *doorbell* on the node (spun by its
executor; its bytes are dropped) and a *shadow* on a hidden node of the same context that no executor
spins, whose samples are taken here through rcl (``rcl_take_serialized_message``, by ctypes on the rcl
the wheels ship) with their message info, GID included. Each doorbell callback drains the shadow; a
shadow sample delivered after its doorbell rang is taken at the next ring or :meth:`AttributedReader.drain`
(the driver drains before it decides a period). The GIDs are the ones ``get_publishers_info_by_topic``
lists (``endpoint_gid``), so a publisher's node name is looked up there.

The layouts below are rcl/rmw Jazzy's (``rmw/types.h``: ``RMW_GID_STORAGE_SIZE`` 16); a driver that cannot
load them refuses to start (it could not tell its commanders apart).
"""

from __future__ import annotations

import ctypes
import time
from collections.abc import Callable
from typing import Any

from rclpy.node import Node
from rclpy.qos import QoSProfile

GID_SIZE = 16  #: RMW_GID_STORAGE_SIZE of rmw Jazzy
RCL_RET_OK = 0
#: How often the node names of unknown GIDs are looked up again at most [s] (discovery names a publisher's
#: node after the publisher itself: "_UNKNOWN_" meanwhile).
NAMES_REFRESH_S = 0.5


class _Allocator(ctypes.Structure):
    _fields_ = [("allocate", ctypes.c_void_p), ("deallocate", ctypes.c_void_p),
                ("reallocate", ctypes.c_void_p), ("zero_allocate", ctypes.c_void_p),
                ("state", ctypes.c_void_p)]  # fmt: skip


class _Uint8Array(ctypes.Structure):  # rcl_serialized_message_t
    _fields_ = [("buffer", ctypes.POINTER(ctypes.c_uint8)), ("buffer_length", ctypes.c_size_t),
                ("buffer_capacity", ctypes.c_size_t), ("allocator", _Allocator)]  # fmt: skip


class _Gid(ctypes.Structure):
    _fields_ = [("implementation_identifier", ctypes.c_char_p), ("data", ctypes.c_uint8 * GID_SIZE)]


class _MessageInfo(ctypes.Structure):  # rmw_message_info_t
    _fields_ = [("source_timestamp", ctypes.c_int64), ("received_timestamp", ctypes.c_int64),
                ("publication_sequence_number", ctypes.c_uint64),
                ("reception_sequence_number", ctypes.c_uint64),
                ("publisher_gid", _Gid), ("from_intra_process", ctypes.c_bool)]  # fmt: skip


_LIBS: dict[str, Any] = {}


def _libs() -> tuple[Any, Any]:
    """Return rcl and rcutils as the process loaded them (rclpy links them), with the signatures used here."""
    if not _LIBS:
        rcl, rcutils = ctypes.CDLL("librcl.so"), ctypes.CDLL("librcutils.so")
        rcutils.rcutils_get_default_allocator.restype = _Allocator
        rcutils.rcutils_uint8_array_init.argtypes = [
            ctypes.POINTER(_Uint8Array),
            ctypes.c_size_t,
            ctypes.POINTER(_Allocator),
        ]
        rcutils.rcutils_uint8_array_fini.argtypes = [ctypes.POINTER(_Uint8Array)]
        rcl.rcl_take_serialized_message.argtypes = [
            ctypes.c_void_p,
            ctypes.POINTER(_Uint8Array),
            ctypes.POINTER(_MessageInfo),
            ctypes.c_void_p,
        ]
        _LIBS.update(rcl=rcl, rcutils=rcutils)
    return _LIBS["rcl"], _LIBS["rcutils"]


def shadow_node(node: Node) -> Node:
    """Return the hidden node (same context, namespace) the shadows of ``node``'s readers live on.

    Made once, destroyed by :func:`destroy_shadow_node` (the owner's close).
    """
    shadow = getattr(node, "_hydro_shadow_node", None)
    if shadow is None:
        # not the process's global arguments: a `-r __node:=name` among them would give it the node's name
        # (the topics are given resolved, the namespace as the node's)
        shadow = Node(f"_{node.get_name()}_publishers", namespace=node.get_namespace(), context=node.context,
                      use_global_arguments=False, start_parameter_services=False,
                      enable_rosout=False)  # fmt: skip
        node._hydro_shadow_node = shadow  # type: ignore[attr-defined]
    return shadow


def destroy_shadow_node(node: Node) -> None:
    """Destroy the hidden node of :func:`shadow_node` made for ``node``, if there is one."""
    shadow = getattr(node, "_hydro_shadow_node", None)
    if shadow is not None:
        node._hydro_shadow_node = None  # type: ignore[attr-defined]
        shadow.destroy_node()


class AttributedReader:
    """A reader of ``topic`` that passes each message with the GID of its publisher.

    ``on_message(data, gid)`` for every message of ``topic`` (raw CDR bytes, the publisher's 16-byte
    GID), in arrival order, from the node's executor thread.

    The two subscriptions are matched with a new publisher one after the other: a sample that reaches the
    doorbell only (the twin not matched yet) has no GID and is not passed to ``on_message``; given
    ``on_bell(data)``, the doorbell's copy of every sample is passed there (the driver latches an e-stop's
    true from it: a stop must not wait for the twin's match).
    """

    def __init__(
        self,
        node: Node,
        msg_type: Any,
        topic: str,
        qos: QoSProfile,
        on_message: Callable[[bytes, bytes], None],
        on_bell: Callable[[bytes], None] | None = None,
        **subscription: Any,
    ) -> None:
        rcl, rcutils = _libs()
        self._rcl, self._rcutils = rcl, rcutils
        self.node = node
        self._on_message = on_message
        self._on_bell = on_bell
        # the twin first: a publisher is then matched with it first as a rule, so its first samples are
        # attributed (a sample the doorbell alone hears is not: see the class docstring)
        self.topic_name: str = node.resolve_topic_name(topic)  # the twin reads exactly this topic
        self._shadow_node = shadow_node(node)
        self._shadow = self._shadow_node.create_subscription(
            msg_type, self.topic_name, lambda _data: None, qos, raw=True, **subscription
        )
        self._doorbell = node.create_subscription(msg_type, topic, self._ring, qos, raw=True, **subscription)
        self._buffer = _Uint8Array()
        allocator = rcutils.rcutils_get_default_allocator()
        if rcutils.rcutils_uint8_array_init(ctypes.byref(self._buffer), 256, ctypes.byref(allocator)) != 0:
            raise RuntimeError(f"{topic}: no buffer for the publisher-attributed reader")
        self._info = _MessageInfo()
        self._names: dict[bytes, str] = {}
        self._names_at = -1e9

    def _ring(self, data: bytes) -> None:
        self.drain()
        if self._on_bell is not None:  # after the drain: the sample's attributed copy has been taken
            self._on_bell(data)

    def drain(self) -> int:
        """Take every sample the shadow holds; the number taken."""
        taken = 0
        buffer, info = self._buffer, self._info
        while True:
            with self._shadow.handle:
                ret = self._rcl.rcl_take_serialized_message(
                    self._shadow.handle.pointer, ctypes.byref(buffer), ctypes.byref(info), None
                )
            if ret != RCL_RET_OK:  # RCL_RET_SUBSCRIPTION_TAKE_FAILED: nothing (more) to take
                return taken
            taken += 1
            data = ctypes.string_at(buffer.buffer, buffer.buffer_length)
            self._on_message(data, bytes(info.publisher_gid.data))

    def publishers(self) -> dict[bytes, str]:
        """The topic's publishers in the graph now: GID → node name ('' while discovery has none)."""
        found = {}
        for i in self.node.get_publishers_info_by_topic(self.topic_name):
            name = "" if "_UNKNOWN_" in i.node_name else f"{i.node_namespace.rstrip('/')}/{i.node_name}"
            found[bytes(i.endpoint_gid)[:GID_SIZE]] = name
        self._names, self._names_at = found, time.monotonic()
        return found

    def name_of(self, gid: bytes) -> str:
        """Return the node name of publisher ``gid``.

        '' when the graph does not know it; looked up again at most every :data:`NAMES_REFRESH_S`.
        """
        name = self._names.get(gid, "")
        if not name and time.monotonic() - self._names_at > NAMES_REFRESH_S:
            name = self.publishers().get(gid, "")
        return name

    @property
    def doorbell(self) -> Any:
        """The subscription the node's executor spins (its publisher count is the topic's matched writers)."""
        return self._doorbell

    def publisher_count(self) -> int:
        """Publishers matched with this reader."""
        return int(self._doorbell.get_publisher_count())

    def destroy(self) -> None:
        """Destroy both subscriptions and free the receive buffer."""
        self.node.destroy_subscription(self._doorbell)
        self._shadow_node.destroy_subscription(self._shadow)
        self._rcutils.rcutils_uint8_array_fini(ctypes.byref(self._buffer))
