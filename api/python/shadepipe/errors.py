"""Typed errors of the shadepipe protocol.

Every error reply of the service carries a stable ``code`` (api/PROTOCOL.md); the client
raises the subclass of :class:`ShadepipeError` that the code belongs to, so callers can
catch what they can act on (``except shadepipe.Overloaded: retry later``) and still read
the exact code, the message and the JSON pointer of the offending field.
"""

from __future__ import annotations

__all__ = [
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


class ShadepipeError(Exception):
    """An error reply of the service, or a failure to talk to it.

    Attributes:
        code: the stable error code, e.g. ``"invalid_request"``.
        message: what went wrong, written for a person.
        path: JSON pointer into the request of the offending value (``"/lights/0/position"``),
            or ``None`` when there is none.
        id: the request's id as the reply echoed it.
        details: the whole error object of the reply, with what some codes add (for
            shader_compile: "stage", "errors" with line numbers, and the driver's "log").
    """

    def __init__(self, code: str, message: str, path: str | None = None, id=None,
                 details: dict | None = None):
        super().__init__(code, message, path)
        self.code = code
        self.message = message
        self.path = path
        self.id = id
        self.details = details or {}

    def __str__(self) -> str:
        where = f" (at {self.path})" if self.path else ""
        return f"{self.code}: {self.message}{where}"


class InvalidRequest(ShadepipeError):
    """The request could not be read or is not valid: invalid_request, invalid_json,
    invalid_utf8, header_too_large, truncated, asset_denied, invalid_gltf, image_decode,
    unsupported_format, io_error. Fix the request; sending it again as it is fails the same way."""


class LimitExceeded(ShadepipeError):
    """A value is past one of the server's limits (limit_exceeded); the message names the
    server flag that sets it."""


class Timeout(ShadepipeError):
    """The render ran past the server's --timeout-ms; its worker was replaced."""


class WorkerCrashed(ShadepipeError):
    """The render worker died while rendering this request. The service was not harmed and
    did not retry the request."""


class Overloaded(ShadepipeError):
    """The server's queue is full (--max-queue), or it has --max-connections open (then
    it closes this connection). Retry later."""


class Unauthorized(ShadepipeError):
    """The service needs a token (its --auth-token-file) and this connection did not send
    the right one first; the service closed the connection. Pass ``token=`` to Client."""


class BackendUnavailable(ShadepipeError):
    """The server could not create an OpenGL context."""


class RenderFailed(ShadepipeError):
    """The render itself failed: gl_error, image_encode, internal, or a code this client does
    not know yet."""


class ShaderCompileError(RenderFailed):
    """A shader failed to compile or link (shader_compile). ``stage``, ``errors`` (each
    with ``line``, ``column``, ``severity``, ``message``) and ``log`` come from the reply."""

    @property
    def stage(self):
        return self.details.get("stage")

    @property
    def errors(self) -> list:
        return self.details.get("errors", [])

    @property
    def log(self):
        return self.details.get("log")


class ProtocolError(ShadepipeError):
    """The service sent something this client cannot read (code ``"protocol_error"``)."""


class ConnectionLost(ShadepipeError):
    """The service closed the stream or went away (code ``"connection_lost"``)."""


_BY_CODE = {
    "invalid_request": InvalidRequest,
    "invalid_json": InvalidRequest,
    "invalid_utf8": InvalidRequest,
    "header_too_large": InvalidRequest,
    "truncated": InvalidRequest,
    "asset_denied": InvalidRequest,
    "invalid_gltf": InvalidRequest,
    "image_decode": InvalidRequest,
    "unsupported_format": InvalidRequest,
    "io_error": InvalidRequest,
    "limit_exceeded": LimitExceeded,
    "timeout": Timeout,
    "worker_crashed": WorkerCrashed,
    "overloaded": Overloaded,
    "unauthorized": Unauthorized,
    "backend_unavailable": BackendUnavailable,
    "shader_compile": ShaderCompileError,
    "gl_error": RenderFailed,
    "image_encode": RenderFailed,
    "internal": RenderFailed,
}


def error_from_reply(header: dict) -> ShadepipeError:
    """The exception for an error reply header ``{"id", "ok": false, "error": {...}}``."""
    error = header.get("error") or {}
    code = str(error.get("code", "internal"))
    cls = _BY_CODE.get(code, RenderFailed)
    return cls(code, str(error.get("message", "")), error.get("path"), header.get("id"),
               dict(error))
