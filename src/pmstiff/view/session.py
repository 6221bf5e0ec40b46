"""A shown meshcat scene: the loopback server, the client and the saved page (any mechanism)."""

from __future__ import annotations

import contextlib
import html as markup
import io
import warnings
import webbrowser
from pathlib import Path

from ..atomic import atomic_write
from ..errors import InputError
from .scene import draw_legend
from .server import Server


class Viewer:
    """A shown scene: live (``url`` http://127.0.0.1:…/static/) or saved (``url`` file://…).

    Attributes:
        vis: the ``meshcat.Visualizer`` (None once closed). server: its :class:`Server`.
        html: the saved page or None. info: what the scene's builder drew, e.g. ``legend`` lines,
            ``title``, ``camera`` (see :func:`pmstiff.view.mechanism.show` for a deformed pose).
    """

    def __init__(self, vis, server: Server) -> None:
        self.vis, self.server, self.info, self.html = vis, server, {}, None
        self.url: str = server.web_url

    def save(self, html: str | Path, controls: bool = True) -> Path:
        """Write the self-contained page of the scene, the legend as an HTML overlay;
        ``controls=False`` hides meshcat's control panel (for stills).

        Raises:
            InputError: the viewer is closed, or ``html`` cannot be written.
        """

        import meshcat.geometry as mg  # deferred: meshcat
        if self.vis is None:
            raise InputError("the viewer is closed: expected a live viewer to save")
        path, legend = Path(html), self.info.get("legend", [])
        self.vis["pmstiff/legend"].delete()              # sprites are blurry beside HTML text
        page = self.vis.static_html()
        if "camera" in self.info:
            draw_legend(self.vis, mg, legend, self.info["camera"])
        text = "<br>".join(markup.escape(t).replace("  ", "&nbsp;&nbsp;") for t in legend)
        if "title" in self.info:                        # the browser tab names machine and pose
            page = page.replace("<title>MeshCat</title>",
                                f"<title>{markup.escape(self.info['title'])} — pmstiff</title>", 1)
        page = page.replace("</body>", '<div style="position:absolute;left:0;top:0;padding:6px 10px;'
                            'font:12px sans-serif;color:#111;background:rgba(255,255,255,.75)">'
                            f"{text}</div><style>{'' if controls else '.dg{display:none}'}</style></body>", 1)
        atomic_write(path, page)
        self.html = path
        return path

    def close(self) -> None:
        """Disconnect and stop the server process (idempotent)."""
        if self.vis is not None:
            self.vis.window.zmq_socket.close(linger=0)
            self.vis = None
        self.server.close()

    @property
    def closed(self) -> bool:
        """True once the server process has stopped."""
        return self.server.proc.poll() is not None

    def __enter__(self) -> "Viewer":
        """The viewer itself; leaving the ``with`` block closes it."""
        return self

    def __exit__(self, *exc) -> None:
        """Close the viewer (stops its server), whatever the exception."""
        self.close()


def start_viewer(build, html, open_browser: bool) -> Viewer:
    """Start a server and a client, ``build(vis, mg) -> info``, then save/open as asked."""
    try:
        with warnings.catch_warnings():              # 0.3.2 imports zmq.eventloop.ioloop
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat  # deferred: meshcat
            import meshcat.geometry as mg  # deferred: meshcat
    except ImportError as exc:                       # pragma: no cover - meshcat is a dependency
        raise ImportError(f"pmstiff.view needs meshcat ({exc}): pip install 'meshcat>=0.3.2'") from exc
    server, viewer = Server(), None
    try:
        with contextlib.redirect_stdout(io.StringIO()):          # meshcat prints its URL
            viewer = Viewer(meshcat.Visualizer(zmq_url=server.zmq_url), server)
        viewer.info = build(viewer.vis, mg)
        if html is not None:
            viewer.save(html)
            viewer.close()
            viewer.url = Path(html).resolve().as_uri()
    except BaseException:                               # Ctrl-C while building included
        viewer.close() if viewer is not None else server.close()
        raise
    if open_browser:
        webbrowser.open(viewer.url, new=2)
    return viewer
