"""Scoring: the aesthetic measures of a picture (measures) and a generation's scores file
(scores)."""

#: The measure that scores and ranks when none is named: the paper's Global Contrast Factor.
DEFAULT_MEASURE = "gcf"
