"""Training, validation and export of the learned planners (see sng/models/README.md)."""
