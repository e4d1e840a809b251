"""Scoring: the aesthetic measures of a picture (measures) and a generation's scores file
(scores)."""
