"""Pictures: the evaluation's figures, perception overlays, videos and ``selfdisc demo``."""
