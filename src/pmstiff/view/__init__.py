"""The 3-D views in meshcat: any mechanism's (:mod:`~pmstiff.view.mechanism`) and the paper machine's
(:mod:`~pmstiff.view.paper`), on a loopback server (:mod:`~pmstiff.view.server`,
:mod:`~pmstiff.view.session`), with Chromium stills (:mod:`~pmstiff.view.stills`)."""
