"""meshcat 0.3.2's zmq/web bridge in a subprocess bound to 127.0.0.1 (its own server listens on
every interface, and its ``Visualizer.close()`` raises), stopped by its handle or when its
parent dies, so that no server outlives pmstiff."""

from __future__ import annotations

import atexit
import os
import selectors
import subprocess
import sys
import tempfile
import time

from ..errors import PmStiffError

# Run as ``python -c``: the bridge with its web server on 127.0.0.1 (0.3.2's listen() has no
# address); it stops when its parent (argv[1]) dies, so a killed client leaves no server.
_SERVER = r"""
import os, sys, tornado.ioloop
from meshcat.servers import zmqserver as zs
class LoopbackBridge(zs.ZMQWebSocketBridge):
    def make_app(self):
        app = super().make_app()
        listen = app.listen
        app.listen = lambda port, **kw: listen(port, address="127.0.0.1", **kw)
        return app
bridge = LoopbackBridge(host="127.0.0.1")
print("zmq_url=" + bridge.zmq_url + "\nweb_url=" + bridge.web_url, flush=True)
sys.stdout = open(os.devnull, "w")
parent = int(sys.argv[1])
tornado.ioloop.PeriodicCallback(lambda: os.getppid() != parent and bridge.ioloop.stop(), 500).start()
try:
    bridge.run()
except KeyboardInterrupt:
    pass
"""
class Server:
    """meshcat 0.3.2's zmq/web bridge as a subprocess, both ports on 127.0.0.1 only.

    Attributes: ``proc`` (Popen), ``zmq_url`` (tcp://127.0.0.1:port), ``web_url`` (http://…).

    Raises:
        PmStiffError: the server did not report its URLs within ``timeout`` (s).
    """

    def __init__(self, timeout: float = 30.0) -> None:
        self._log = tempfile.TemporaryFile()
        self.proc = subprocess.Popen([sys.executable, "-u", "-c", _SERVER, str(os.getpid())],
                                     stdout=subprocess.PIPE, stderr=self._log, stdin=subprocess.DEVNULL,
                                     start_new_session=True)       # Ctrl-C reaches us, we stop it
        atexit.register(self.close)
        text, sel = b"", selectors.DefaultSelector()
        sel.register(self.proc.stdout, selectors.EVENT_READ)
        deadline = time.monotonic() + timeout
        while text.count(b"\n") < 2 and time.monotonic() < deadline and self.proc.poll() is None:
            if sel.select(0.2):            # raw reads: a buffered readline would hide line 2
                text += os.read(self.proc.stdout.fileno(), 4096)
        sel.close()
        urls = dict(line.partition("=")[::2] for line in text.decode().split())
        if not {"zmq_url", "web_url"} <= set(urls):
            self._log.seek(0)
            err = self._log.read().decode(errors="replace")[-2000:]
            self.close()
            raise PmStiffError(f"the meshcat server did not start within {timeout:g} s: {err!r}")
        self.zmq_url, self.web_url = urls["zmq_url"], urls["web_url"]

    def close(self) -> None:
        """Terminate the process (SIGTERM; SIGKILL after 5 s) and reap it. Idempotent."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for f in (self.proc.stdout, self._log):
            if not f.closed:
                f.close()
        atexit.unregister(self.close)
