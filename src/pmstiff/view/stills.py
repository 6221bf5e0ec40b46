"""Stills of the viewer's scene: headless Chromium renders the saved page to PNG (software WebGL;
the flags are in :func:`render_png`). The report's still is :mod:`pmstiff.report.views`."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from ..errors import PmStiffError


class BrowserNotFoundError(PmStiffError, RuntimeError):
    """No Chromium to render a still; the message says how to install one."""


def browser() -> str:
    """Path of a Chromium (env ``PMSTIFF_CHROMIUM``, chromium, chromium-browser, google-chrome).

    Raises:
        BrowserNotFoundError: none is on PATH (the message says how to install one).
    """
    for name in filter(None, (os.environ.get("PMSTIFF_CHROMIUM"), "chromium", "chromium-browser",
                              "google-chrome")):
        if shutil.which(name):
            return shutil.which(name)
    raise BrowserNotFoundError("no Chromium found (PMSTIFF_CHROMIUM, chromium, chromium-browser, "
                               "google-chrome): install one, e.g. `apt-get install -y "
                               "--no-install-recommends chromium` on Debian")


def render_png(html: str | Path, png_path: str | Path, window: tuple[int, int] = (800, 600),
               timeout: float = 120.0) -> Path:
    """Screenshot a page of ``window`` px with headless Chromium, software WebGL (SPEC flags).

    Raises:
        BrowserNotFoundError: no Chromium. PmStiffError: Chromium failed or wrote no PNG.
    """
    png, page = Path(png_path).resolve(), Path(html).resolve()
    png.parent.mkdir(parents=True, exist_ok=True)
    png.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory(prefix="pmstiff-chromium-") as profile:
        flags = ("headless no-sandbox disable-gpu disable-quic no-first-run disable-background-networking "
                 "disable-component-update disable-sync use-angle=swiftshader enable-unsafe-swiftshader "
                 "hide-scrollbars virtual-time-budget=5000").split()      # the budget lets WebGL draw
        cmd = [browser(), *(f"--{f}" for f in flags), f"--user-data-dir={profile}",
               f"--window-size={window[0]},{window[1]}", f"--screenshot={png}", page.as_uri()]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True)
        try:
            out, _ = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, 9)                   # its own session: only its helpers
            out, _ = proc.communicate()
    if proc.returncode != 0 or not png.is_file():
        raise PmStiffError(f"chromium exited {proc.returncode} without writing {png}: "
                           f"{out.decode(errors='replace')[-1500:]}")
    return png
