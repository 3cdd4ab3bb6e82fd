"""Reporting: tables, LaTeX, figures and HTML for people to read."""
