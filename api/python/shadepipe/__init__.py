"""Python client of shadepipe, a headless OpenGL rendering service.

    import shadepipe

    with shadepipe.Client() as sp:            # spawns `shadepipe serve` ($SHADEPIPE_BIN)
        png = sp.render({"width": 256, "height": 256})
        pngs = sp.render_many([{"width": 64, "height": 64}] * 10)
        print(sp.info()["gl_renderer"])

Standard library only. See api/PROTOCOL.md for the wire protocol and api/REQUEST.md for
requests.
"""

from .client import Client, Reply, encode_message
from .errors import (
    BackendUnavailable,
    ConnectionLost,
    InvalidRequest,
    LimitExceeded,
    Overloaded,
    ProtocolError,
    RenderFailed,
    ShaderCompileError,
    ShadepipeError,
    Timeout,
    Unauthorized,
    WorkerCrashed,
    error_from_reply,
)

__all__ = [
    "Client",
    "Reply",
    "encode_message",
    "ShadepipeError",
    "InvalidRequest",
    "LimitExceeded",
    "Timeout",
    "WorkerCrashed",
    "Overloaded",
    "Unauthorized",
    "BackendUnavailable",
    "RenderFailed",
    "ShaderCompileError",
    "ProtocolError",
    "ConnectionLost",
    "error_from_reply",
]
