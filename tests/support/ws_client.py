"""A minimal WebSocket client (Python standard library) for tests and benchmarks of the live
view: it speaks just enough foxglove.websocket.v1 to subscribe to every advertised channel,
and then reads nothing more, like a viewer that hangs."""
import base64
import json
import os
import socket
import time


class stuck_client:
    """A WebSocket client that subscribes to every channel and then never reads (Python sockets)."""

    def __init__(self, ws_url):
        host, port = ws_url[len("ws://"):].rsplit(":", 1)
        self.sock = socket.create_connection((host, int(port)), timeout=30)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET / HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                           f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                           f"Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            head += self.sock.recv(1)
        if b" 101 " not in head.split(b"\r\n")[0]:
            raise RuntimeError(f"stuck client: no WebSocket upgrade: {head[:200]!r}")
        self.channels = {}

    def frame(self):
        def exact(n):
            b = b""
            while len(b) < n:
                c = self.sock.recv(n - len(b))
                if not c:
                    raise EOFError
                b += c
            return b
        h = exact(2)
        n = h[1] & 0x7F
        if n == 126:
            n = int.from_bytes(exact(2), "big")
        elif n == 127:
            n = int.from_bytes(exact(8), "big")
        return h[0] & 0x0F, exact(n)

    def send_text(self, text):
        data = text.encode()
        mask = os.urandom(4)
        n = len(data)
        head = bytes([0x81]) + (bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + n.to_bytes(2, "big"))
        self.sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def subscribe_all(self, want_topic, timeout=60):
        t0 = time.time()
        while want_topic not in self.channels.values() and time.time() - t0 < timeout:
            op, payload = self.frame()
            if op == 1:
                msg = json.loads(payload)
                if msg.get("op") == "advertise":
                    self.channels.update({c["id"]: c["topic"] for c in msg["channels"]})
        subs = [{"id": i, "channelId": c} for i, c in enumerate(self.channels)]
        self.send_text(json.dumps({"op": "subscribe", "subscriptions": subs}))
        return len(subs)

