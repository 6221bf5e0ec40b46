"""What pmstiff reads and writes on disk: output paths checked first and files written atomically
(:mod:`~pmstiff.io.outputs`), κ maps (:mod:`~pmstiff.io.mapfile`), figures (:mod:`~pmstiff.io.plots`)
and design files (:mod:`~pmstiff.io.designs`)."""
