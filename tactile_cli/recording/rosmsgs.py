"""The Schunk driver's message types for ``rosbags``: ROS 1 and ROS 2 definitions, typestores.

The ROS 1 texts are those of the public driver package (ipa320/schunk_modular_robotics,
``schunk_sdh/msg/TactileSensor.msg`` and ``TactileMatrix.msg``; their ROS 1 md5 sums are
``c6176a03c00cccf1b8efd3037de0d45d`` and ``ab718b6c1d4d719110707994d2e325e4``). The driver
was never ported to ROS 2, so the ROS 2 form is this project's: the same fields, with
``std_msgs/msg/Header`` (no ``seq``). ``sensor_msgs/JointState`` comes with the standard
typestores of ``rosbags``.

:func:`typestore` gives a typestore (cached) with the standard types and the driver's;
:func:`types_of_schema` registers the definitions a file embeds; :func:`structure` is the
shape of a type (field names and base types, nested), used to recognise a definition that
matches the driver's whatever its text (comments, ``pkg/Name`` or ``pkg/msg/Name``).
"""

from __future__ import annotations

import functools
from typing import Any

from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore

from .schema import MSGDEFS, TYPE_JOINT_STATE, TYPE_TACTILE

TYPE_MATRIX = "schunk_sdh/msg/TactileMatrix"

#: the driver's own ``.msg`` texts (ROS 1)
ROS1_MSG = {
    TYPE_MATRIX: "uint32 matrix_id\nint16 cells_x\nint16 cells_y\nint16[] tactile_array\n",
    TYPE_TACTILE: "#tactile sensor data in 2D grid\nHeader header\nschunk_sdh/TactileMatrix[] tactile_matrix\n",
}
#: the ROS 2 form (this project's: the same fields)
ROS2_MSG = {
    TYPE_MATRIX: ROS1_MSG[TYPE_MATRIX],
    TYPE_TACTILE: "std_msgs/Header header\nschunk_sdh/TactileMatrix[] tactile_matrix\n",
}


@functools.lru_cache(maxsize=None)
def typestore(ros1: bool):
    """A typestore with the standard ROS types (Noetic or Humble) and the driver's types."""
    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    texts = ROS1_MSG if ros1 else ROS2_MSG
    types: dict[str, Any] = {}
    for name in (TYPE_MATRIX, TYPE_TACTILE):
        types.update(get_types_from_msg(texts[name], name))
    ts.register(types)
    return ts


def msg_name(name: str) -> str:
    """``pkg/Name`` or ``pkg/msg/Name`` -> ``pkg/msg/Name``."""
    if "/msg/" in name or name.count("/") != 1:
        return name
    pkg, _, base = name.partition("/")
    return f"{pkg}/msg/{base}"


#: the line before each definition of a ``ros2idl`` schema after the first (rosbag2's MCAP storage)
_IDL_SEPARATOR = "=" * 80 + "\n"


@functools.lru_cache(maxsize=256)
def types_of_schema(name: str, text: str, encoding: str = "ros2msg") -> tuple[str, dict]:
    """The types of one embedded definition (``ros2msg`` / ``ros1msg`` text with its
    dependencies, or ``ros2idl`` / ``omgidl``: IDL modules, several joined by ``IDL:``
    headers): ``(pkg/msg/Name, {type: fielddefs})``. Raises ValueError for a text rosbags
    cannot parse."""
    typename = msg_name(name)
    try:
        if encoding in ("ros2idl", "omgidl"):
            types: dict = {}
            parts = text.split(_IDL_SEPARATOR)[1:] if text.startswith(_IDL_SEPARATOR + "IDL: ") else [text]
            for part in parts:
                idl = part.split("\n", 1)[1] if part.startswith("IDL: ") else part
                # the preprocessor's lines (#include "std_msgs/msg/Header.idl", #pragma): every
                # definition the schema needs is in it, and rosbags' IDL grammar has none
                idl = "\n".join(line for line in idl.splitlines() if not line.lstrip().startswith("#"))
                types.update(get_types_from_idl(idl))
            if typename not in types:
                raise ValueError(f"it does not define {typename}")
            return typename, types
        return typename, dict(get_types_from_msg(text, typename))
    except Exception as exc:  # rosbags raises its own parse errors, and others on garbage
        raise ValueError(" ".join(str(exc).split())[:160] or type(exc).__name__) from None


@functools.lru_cache(maxsize=256)
def store_of_schema(name: str, text: str, ros1: bool, encoding: str = "ros2msg"):
    """A typestore in which the type of an embedded definition can be (de)serialised."""
    typename, types = types_of_schema(name, text, encoding)
    for store in (Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE, Stores.EMPTY):
        ts = get_typestore(store)
        try:
            ts.register(types)
        except Exception:  # a standard type defined otherwise in the file: only the file's types
            continue
        return typename, ts
    raise ValueError("its types cannot be registered")


def structure(ts, typename: str, depth: int = 0) -> tuple:
    """The shape of ``typename`` in ``ts``: ((field, kind), ...) with nested shapes."""
    if depth > 8:
        raise ValueError("type nesting too deep")
    out = []
    for field, (node, detail) in ts.fielddefs[typename][1]:
        out.append((field, _shape(ts, node, detail, depth)))
    return tuple(out)


def _shape(ts, node, detail, depth):
    kind = getattr(node, "name", str(node))
    if kind == "BASE":
        return detail[0]
    if kind == "NAME":
        return structure(ts, detail, depth + 1)
    inner, size = detail
    return (kind, size, _shape(ts, inner[0], inner[1], depth))


@functools.lru_cache(maxsize=None)
def driver_structure(typename: str, ros1: bool) -> tuple:
    """The shape of the driver's JointState or TactileSensor (ROS 1 or ROS 2)."""
    return structure(typestore(ros1), typename)


def is_driver_type(ts, typename: str, ros1: bool) -> bool:
    """Whether ``typename`` in ``ts`` has exactly the shape of the driver's type."""
    try:
        return structure(ts, typename) == driver_structure(typename, ros1)
    except (KeyError, ValueError):
        return False


def has_driver_shape(ts, typename: str, driver_typename: str, ros1: bool) -> bool:
    """Whether ``typename`` in ``ts`` has exactly the fields of the driver's ``driver_typename``
    (the same message under another package's name)."""
    try:
        return structure(ts, typename) == driver_structure(driver_typename, ros1)
    except (KeyError, ValueError):
        return False


def ros2_definition(typename: str) -> str:
    """The ROS 2 definition text this project writes for ``typename`` (MCAP ``ros2msg``)."""
    return MSGDEFS[typename]


__all__ = ["ROS1_MSG", "ROS2_MSG", "TYPE_JOINT_STATE", "TYPE_MATRIX", "TYPE_TACTILE", "driver_structure",
           "has_driver_shape", "is_driver_type", "msg_name", "store_of_schema", "structure", "typestore",
           "types_of_schema"]
