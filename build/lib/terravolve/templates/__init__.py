"""The POV-Ray scene and HTML page templates, installed as the data package terravolve.templates."""
