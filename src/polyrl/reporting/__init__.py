"""Figures, tables and statistics from walks and run directories."""
