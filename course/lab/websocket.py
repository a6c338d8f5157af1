"""The kernel websocket of the course command: small messages leave at once (``TCP_NODELAY``).

Tornado's websockets keep Nagle's algorithm on unless told otherwise (see
``tornado.websocket.WebSocketHandler.set_nodelay``), and jupyter_server does not tell them.
A kernel answers a playground's pointer message with three small websocket messages (status
busy, the frame, status idle): with Nagle on, the frame waits for the browser to acknowledge
the first one, and a delayed acknowledgement takes up to 40 ms on Linux. That wait, not the
solve, was most of a drag's latency. :func:`course.lab.launch.lab_command` selects this connection
class with ``--ServerApp.kernel_websocket_connection_class``, a documented Jupyter option.

>>> from course.lab.websocket import NoDelayConnection
>>> NoDelayConnection.__mro__[1].__name__
'ZMQChannelsWebsocketConnection'
"""

from __future__ import annotations

from jupyter_server.services.kernels.connection.channels import ZMQChannelsWebsocketConnection

__all__ = ["NoDelayConnection"]


class NoDelayConnection(ZMQChannelsWebsocketConnection):
    """Jupyter's kernel websocket connection, with ``TCP_NODELAY`` set on the websocket when it connects."""

    def connect(self):
        self.websocket_handler.set_nodelay(True)
        return super().connect()
