"""SAQ sweep: base-excitation sweep, MCAP recording, replay and transmissibility analysis."""

__version__ = "0.1.0"
