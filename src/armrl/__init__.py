"""armrl: knowledge transfer from expert demonstrations in continuous state-action spaces."""

__version__ = "0.1.0"
