"""Ground decoder of the dual-arm space robot HIL link, driven by the dictionary.

Everything this package knows of the link (message types, payload layouts, enumerations,
fault bits, telemetry channels) it reads from ``dictionary/dsr.toml``; nothing of it is
written here. ``docs/PROTOCOL.md`` is the interface control document.
"""

from .capture import CaptureError, Record, read_capture
from .dictionary import Dictionary, DictionaryError
from .wire import Counters, DecodeError, Frame, FrameDecoder, encode_frame

__all__ = [
    "CaptureError",
    "Counters",
    "DecodeError",
    "Dictionary",
    "DictionaryError",
    "Frame",
    "FrameDecoder",
    "Record",
    "encode_frame",
    "read_capture",
]
