"""The 3-D views in meshcat: one viewer for any mechanism (:mod:`~pmstiff.view.mechanism`: the deformed
pose, optionally each member's wrench; :mod:`~pmstiff.view.modes`: natural modes) and the paper
machine's thin layer on it (:mod:`~pmstiff.view.paper`: its heading, its helix), on a loopback server
(:mod:`~pmstiff.view.server`, :mod:`~pmstiff.view.session`), with Chromium stills
(:mod:`~pmstiff.view.stills`)."""
