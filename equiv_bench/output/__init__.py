"""What a person reads: the run folder (``report``), plots, videos and terminal tables."""
